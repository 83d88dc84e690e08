within KaxanROV;
package Mechanics "Kinematics and rigid-body kinetics of the 6-DOF vehicle (thesis §2.2-2.3)"
  annotation(Documentation(info="<html>
<p><code>Kinematics</code> integrates &eta;&#775; = J(&eta;)&nu; (eq. 2.9);
<code>RigidBody</code> integrates M&nu;&#775; + C<sub>RB</sub>(&nu;)&nu; = &tau; + &tau;<sub>hydro</sub>
with M = M<sub>RB</sub> + M<sub>A</sub> (eq. 2.11-2.14, 2.18).</p>
</html>"));
end Mechanics;
