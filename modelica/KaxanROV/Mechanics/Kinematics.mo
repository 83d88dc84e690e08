within KaxanROV.Mechanics;
block Kinematics "Earth-fixed position and attitude from body velocities, der(eta) = J(eta)*nu (thesis eq. 2.9)"
  parameter Types.Position eta1_start[3] = {0.0, 0.0, 0.0} "Initial position {x, y, z} in NED (z down)";
  parameter Types.Angle eta2_start[3] = {0.0, 0.0, 0.0} "Initial Euler angles {phi, theta, psi}";
  Interfaces.RealInput nu[6] "Body-frame velocity {u, v, w, p, q, r}";
  Interfaces.RealOutput eta[6](start = {eta1_start[1], eta1_start[2], eta1_start[3], eta2_start[1], eta2_start[2], eta2_start[3]}, each fixed = true) "Position and attitude {x, y, z, phi, theta, psi}";
  Real Jeta[6,6] "Kinematic transformation J(eta), eq. 2.9";
equation
  Jeta = Functions.J(eta);
  der(eta) = Jeta*nu;
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.5, 2.6 and 2.9 (Fossen 1994 eq. 2.40):
&eta;&#775;<sub>1</sub> = J<sub>1</sub>(&eta;<sub>2</sub>)&nu;<sub>1</sub>,
&eta;&#775;<sub>2</sub> = J<sub>2</sub>(&eta;<sub>2</sub>)&nu;<sub>2</sub>. The Euler angles are
integrated freely (&psi; is not wrapped), so the heading is continuous; the heading controller
wraps its error instead. Singular at &theta; = &plusmn;90&deg; (see
<code>Functions.J2</code>).</p>
</html>"));
end Kinematics;
