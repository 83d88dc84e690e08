within KaxanROV.Functions;
function currentVelocity "Body-frame current velocity nu_c from speed, angle of attack and sideslip (thesis eq. 2.18-2.19)"
  input Real Vc "Current speed V_c, m/s";
  input Real alpha "Angle of attack alpha_c of the current, rad";
  input Real beta "Sideslip angle beta_c of the current, rad";
  input Real R[3,3] "Body -> NED rotation J1(eta2) of the vehicle, eq. 2.4";
  output Real nu_c[6] "Current velocity in the body frame {u_c, v_c, w_c, 0, 0, 0}";
protected
  Real nu_cE[3] = {Vc*cos(alpha)*cos(beta), Vc*sin(beta), Vc*sin(alpha)*cos(beta)} "Current velocity in NED, eq. 2.19 (R_y,alpha^T R_z,-beta^T [Vc, 0, 0])";
algorithm
  nu_c := {R[1,1]*nu_cE[1] + R[2,1]*nu_cE[2] + R[3,1]*nu_cE[3],
           R[1,2]*nu_cE[1] + R[2,2]*nu_cE[2] + R[3,2]*nu_cE[3],
           R[1,3]*nu_cE[1] + R[2,3]*nu_cE[2] + R[3,3]*nu_cE[3],
           0.0, 0.0, 0.0};
  annotation(Documentation(info="<html>
<p>Thesis §2.4 (Fossen 1994 §3.5.2): the irrotational current of speed V<sub>c</sub>, angle of
attack &alpha; and sideslip &beta; has the earth-fixed velocity
&nu;<sub>c</sub><sup>E</sup> = V<sub>c</sub> [cos&alpha; cos&beta;, sin&beta;, sin&alpha; cos&beta;]<sup>T</sup>;
eq. 2.19 rotates it into the body frame, &nu;<sub>c</sub> = [J<sub>1</sub><sup>T</sup>(&eta;<sub>2</sub>)
&nu;<sub>c</sub><sup>E</sup>; 0, 0, 0] (J<sub>1</sub> is orthogonal, so J<sub>1</sub><sup>-1</sup> =
J<sub>1</sub><sup>T</sup>; the current is irrotational, so its angular part is zero). R = J<sub>1</sub>(&eta;<sub>2</sub>) is
an input, so the vehicle evaluates it once (<code>Mechanics.Kinematics</code>).</p>
</html>"));
end currentVelocity;
