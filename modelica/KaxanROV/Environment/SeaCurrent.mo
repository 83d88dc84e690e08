within KaxanROV.Environment;
block SeaCurrent "Irrotational sea current: body-frame current and relative velocity (thesis eq. 2.18-2.19)"
  Interfaces.RealInput speed "Current speed V_c, m/s";
  Interfaces.RealInput alpha "Angle of attack alpha_c of the current, rad";
  Interfaces.RealInput beta "Sideslip angle beta_c of the current, rad";
  Interfaces.RealInput eta[6] "Position and attitude of the vehicle";
  Interfaces.RealInput nu[6] "Body-frame velocity of the vehicle";
  Interfaces.RealInput R[3,3] "Body -> NED rotation J1(eta2) of the vehicle";
  Interfaces.RealOutput nu_c[6] "Current velocity in the body frame {u_c, v_c, w_c, 0, 0, 0}";
  Interfaces.RealOutput nu_r[6] "Velocity relative to the water, nu_r = nu - nu_c";
equation
  nu_c = Functions.currentVelocity(speed, alpha, beta, R);
  nu_r = nu - nu_c;
  annotation(Documentation(info="<html>
<p>Thesis §2.4: &nu;<sub>c</sub><sup>E</sup> = V<sub>c</sub>[cos&alpha; cos&beta;, sin&beta;,
sin&alpha; cos&beta;]<sup>T</sup> in NED, rotated into the body frame by eq. 2.19
(<code>Functions.currentVelocity</code>), and &nu;<sub>r</sub> = &nu; - &nu;<sub>c</sub> (eq. 2.18).
Speed and direction are inputs and may change during a run (the thesis' future work, §6.3);
the model assumes d&nu;<sub>c</sub><sup>E</sup>/dt &asymp; 0, so a sudden change acts as a step in
the relative velocity, not as an impulse.</p>
</html>"));
end SeaCurrent;
