within KaxanROV.Functions;
function J2 "Angular-velocity transformation body rates -> Euler-angle rates, J2(eta2) (thesis eq. 2.8)"
  input Real eta2[3] "Euler angles {phi, theta, psi}, rad";
  output Real T[3,3] "J2(eta2), so that der(eta2) = J2(eta2)*nu2";
protected
  Real cphi = cos(eta2[1]) "cos(phi)";
  Real sphi = sin(eta2[1]) "sin(phi)";
  Real cth = cos(eta2[2]) "cos(theta); zero at theta = +-90 deg (singular)";
  Real tth = tan(eta2[2]) "tan(theta)";
algorithm
  T := {{1.0, sphi*tth, cphi*tth},
        {0.0, cphi, -sphi},
        {0.0, sphi/cth, cphi/cth}};
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.8 (Fossen 1994 eq. 2.28).</p>
<p><b>Singularity:</b> J<sub>2</sub> contains tan(&theta;) and 1/cos(&theta;) and is undefined
at &theta; = &plusmn;90&deg; (the Euler-angle gimbal lock). The thesis (end of §2.2) accepts
this because the KAXAN is very stable in pitch (its centre of buoyancy is above its centre of
gravity, so &theta; stays within a few degrees); the same assumption holds here. No guard is
added: a simulation that reaches &theta; &asymp; &plusmn;90&deg; fails with a division by zero
rather than silently producing wrong angles. A quaternion formulation would be needed for
such manoeuvres.</p>
</html>"));
end J2;
