within KaxanROV.Functions;
function J1J2 "Both Euler-angle transformations J1(eta2) and J2(eta2) (thesis eq. 2.4, 2.8) from one set of sines and cosines"
  input Real eta2[3] "Euler angles {phi, theta, psi} (zyx convention), rad";
  output Real R[3,3] "J1(eta2), body -> NED: der(eta1) = J1*nu1";
  output Real T[3,3] "J2(eta2), body rates -> Euler-angle rates: der(eta2) = J2*nu2";
protected
  Real cphi = cos(eta2[1]) "cos(phi)";
  Real sphi = sin(eta2[1]) "sin(phi)";
  Real cth = cos(eta2[2]) "cos(theta); zero at theta = +-90 deg (J2 singular)";
  Real sth = sin(eta2[2]) "sin(theta)";
  Real cpsi = cos(eta2[3]) "cos(psi)";
  Real spsi = sin(eta2[3]) "sin(psi)";
  Real tth = sth/cth "tan(theta)";
algorithm
  R := {{cpsi*cth, -spsi*cphi + cpsi*sth*sphi, spsi*sphi + cpsi*cphi*sth},
        {spsi*cth, cpsi*cphi + sphi*sth*spsi, -cpsi*sphi + sth*spsi*cphi},
        {-sth, cth*sphi, cth*cphi}};
  T := {{1.0, sphi*tth, cphi*tth},
        {0.0, cphi, -sphi},
        {0.0, sphi/cth, cphi/cth}};
  annotation(Documentation(info="<html>
<p>The matrices of <code>J1</code> and <code>J2</code> in one function, so that the six sines and
cosines are evaluated once (tan &theta; = sin &theta;/cos &theta;). <code>Mechanics.Kinematics</code>
uses it; <code>J1</code>, <code>J2</code> and <code>J</code> remain for other uses.</p>
</html>"));
end J1J2;
