within KaxanROV.Functions;
function J "6-DOF kinematic transformation J(eta) = diag(J1, J2) (thesis eq. 2.9)"
  input Real eta[6] "Position and attitude {x, y, z, phi, theta, psi}";
  output Real Jeta[6,6] "J(eta), so that der(eta) = J(eta)*nu";
protected
  Real R[3,3] = J1({eta[4], eta[5], eta[6]}) "J1(eta2), eq. 2.4";
  Real T[3,3] = J2({eta[4], eta[5], eta[6]}) "J2(eta2), eq. 2.8";
algorithm
  Jeta := {{R[1,1], R[1,2], R[1,3], 0.0, 0.0, 0.0},
           {R[2,1], R[2,2], R[2,3], 0.0, 0.0, 0.0},
           {R[3,1], R[3,2], R[3,3], 0.0, 0.0, 0.0},
           {0.0, 0.0, 0.0, T[1,1], T[1,2], T[1,3]},
           {0.0, 0.0, 0.0, T[2,1], T[2,2], T[2,3]},
           {0.0, 0.0, 0.0, T[3,1], T[3,2], T[3,3]}};
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.9: J(&eta;<sub>2</sub>) = [J<sub>1</sub> 0; 0 J<sub>2</sub>] (Fossen 1994
eq. 2.40). Inherits the &theta; = &plusmn;90&deg; singularity of <code>J2</code>.</p>
</html>"));
end J;
