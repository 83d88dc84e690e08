within KaxanROV;
package Hydrodynamics "Added-mass Coriolis, damping and restoring loads (thesis §2.3.2-2.3.5)"
  annotation(Documentation(info="<html>
<p>Each block outputs a load (force and moment, body frame) that enters the right-hand side of
eq. 2.18: &tau;<sub>hydro</sub> = -C<sub>A</sub>(&nu;<sub>r</sub>)&nu;<sub>r</sub>
- D(&nu;<sub>r</sub>)&nu;<sub>r</sub> - g(&eta;). The velocity inputs are the velocities relative
to the water, &nu;<sub>r</sub> = &nu; - &nu;<sub>c</sub> (§2.4).</p>
</html>"));
end Hydrodynamics;
