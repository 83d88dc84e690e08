within KaxanROV.Mechanics;
block Kinematics "Earth-fixed position and attitude from body velocities, der(eta) = J(eta)*nu (thesis eq. 2.9); the rotation J1(eta2) for the other loads"
  parameter Types.Position eta1_start[3] = {0.0, 0.0, 0.0} "Initial position {x, y, z} in NED (z down)";
  parameter Types.Angle eta2_start[3] = {0.0, 0.0, 0.0} "Initial Euler angles {phi, theta, psi}";
  Interfaces.RealInput nu[6] "Body-frame velocity {u, v, w, p, q, r}";
  Interfaces.RealOutput eta[6](start = {eta1_start[1], eta1_start[2], eta1_start[3], eta2_start[1], eta2_start[2], eta2_start[3]}, each fixed = true) "Position and attitude {x, y, z, phi, theta, psi}";
  Interfaces.RealOutput R[3,3] "Body -> NED rotation J1(eta2), eq. 2.4 (for the loads that need it)";
  Real T[3,3] "Body rates -> Euler-angle rates J2(eta2), eq. 2.8";
equation
  (R, T) = Functions.J1J2({eta[4], eta[5], eta[6]});
  // J(eta) = diag(J1, J2), eq. 2.9, applied block by block
  der(eta) = cat(1, R*{nu[1], nu[2], nu[3]}, T*{nu[4], nu[5], nu[6]});
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.5, 2.6 and 2.9 (Fossen 1994 eq. 2.40):
&eta;&#775;<sub>1</sub> = J<sub>1</sub>(&eta;<sub>2</sub>)&nu;<sub>1</sub>,
&eta;&#775;<sub>2</sub> = J<sub>2</sub>(&eta;<sub>2</sub>)&nu;<sub>2</sub>. The Euler angles are
integrated freely (&psi; is not wrapped), so the heading is continuous; the heading controller
wraps its error instead. Singular at &theta; = &plusmn;90&deg; (see
<code>Functions.J2</code>).</p>
<p>The rotation R = J<sub>1</sub>(&eta;<sub>2</sub>) is also an output: the sea current, the
restoring forces, the contacts and the attachment point take it from here instead of each
evaluating J<sub>1</sub> again, so one evaluation of the model computes it once
(<code>Functions.J</code> builds the same diag(J<sub>1</sub>, J<sub>2</sub>) as one 6x6 matrix).</p>
</html>"));
end Kinematics;
