within KaxanROV.Functions;
function restoringForces "Restoring forces and moments g(eta) of weight and buoyancy (thesis eq. 2.16)"
  input Real R[3,3] "Body -> NED rotation J1(eta2), eq. 2.4";
  input Real W "Weight m*g, N";
  input Real B "Buoyancy rho*g*volume, N";
  input Real rG[3] "Centre of gravity in the body frame, m";
  input Real rB[3] "Centre of buoyancy in the body frame, m";
  output Real g[6] "g(eta) = -[f_G + f_B; r_G x f_G + r_B x f_B]";
protected
  Real fG[3] = {R[3,1], R[3,2], R[3,3]}*W "Weight in the body frame, J1^T*{0, 0, W}";
  Real fB[3] = -{R[3,1], R[3,2], R[3,3]}*B "Buoyancy in the body frame, J1^T*{0, 0, -B}";
  Real mG[3] = cross(rG, fG) "Moment of the weight about the body origin";
  Real mB[3] = cross(rB, fB) "Moment of the buoyancy about the body origin";
algorithm
  g := -{fG[1] + fB[1], fG[2] + fB[2], fG[3] + fB[3], mG[1] + mB[1], mG[2] + mB[2], mG[3] + mB[3]};
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.16 (Fossen 1994 eq. 2.170-2.171), general form with W = m g,
B = &rho; g &nabla;, centre of gravity r<sub>G</sub> and centre of buoyancy r<sub>B</sub>:
g(&eta;) = -[f<sub>G</sub> + f<sub>B</sub>; r<sub>G</sub>&times;f<sub>G</sub> + r<sub>B</sub>&times;f<sub>B</sub>]
with f<sub>G</sub> = J<sub>1</sub><sup>T</sup>[0, 0, W]<sup>T</sup> and
f<sub>B</sub> = -J<sub>1</sub><sup>T</sup>[0, 0, B]<sup>T</sup> (buoyancy acts upwards, -z in NED).
Expanded this is Fossen's</p>
<pre>  [ (W-B) s(theta)
   -(W-B) c(theta) s(phi)
   -(W-B) c(theta) c(phi)
   -(yG W - yB B) c(theta) c(phi) + (zG W - zB B) c(theta) s(phi)
    (zG W - zB B) s(theta)        + (xG W - xB B) c(theta) c(phi)
   -(xG W - xB B) c(theta) s(phi) - (yG W - yB B) s(theta) ]</pre>
<p>The thesis' printed eq. 2.16 has a minus sign before the (x<sub>G</sub>W - x<sub>B</sub>B) term of
the pitch row; its own neutrally buoyant special case (same section) and Fossen have the plus
sign used here. The thesis code (appendix E.4) only keeps the z<sub>B</sub> terms for W = B.</p>
</html>"));
end restoringForces;
