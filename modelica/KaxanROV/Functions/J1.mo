within KaxanROV.Functions;
function J1 "Linear-velocity transformation body -> NED, J1(eta2) (thesis eq. 2.4)"
  input Real eta2[3] "Euler angles {phi, theta, psi} (zyx convention), rad";
  output Real R[3,3] "J1(eta2), so that der(eta1) = J1(eta2)*nu1";
protected
  Real cphi = cos(eta2[1]) "cos(phi)";
  Real sphi = sin(eta2[1]) "sin(phi)";
  Real cth = cos(eta2[2]) "cos(theta)";
  Real sth = sin(eta2[2]) "sin(theta)";
  Real cpsi = cos(eta2[3]) "cos(psi)";
  Real spsi = sin(eta2[3]) "sin(psi)";
algorithm
  R := {{cpsi*cth, -spsi*cphi + cpsi*sth*sphi, spsi*sphi + cpsi*cphi*sth},
        {spsi*cth, cpsi*cphi + sphi*sth*spsi, -cpsi*sphi + sth*spsi*cphi},
        {-sth, cth*sphi, cth*cphi}};
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.4, J<sub>1</sub>(&eta;<sub>2</sub>) = C<sub>z,&psi;</sub><sup>T</sup>
C<sub>y,&theta;</sub><sup>T</sup> C<sub>x,&phi;</sub><sup>T</sup> (Fossen 1994 eq. 2.18), the
rotation matrix from the body frame to the earth-fixed (NED) frame. It is orthogonal:
J<sub>1</sub><sup>-1</sup> = J<sub>1</sub><sup>T</sup>.</p>
</html>"));
end J1;
