within KaxanROV.Hydrodynamics;
block Damping "Linear plus quadratic diagonal damping load -D(nu_r)*nu_r (thesis §2.3.3, §2.3.5)"
  parameter Types.TranslationalDampingConstant X_u "Linear surge damping, X_u";
  parameter Types.TranslationalDampingConstant Y_v "Linear sway damping, Y_v";
  parameter Types.TranslationalDampingConstant Z_w "Linear heave damping, Z_w";
  parameter Types.RotationalDampingConstant K_p "Linear roll damping, K_p";
  parameter Types.RotationalDampingConstant M_q "Linear pitch damping, M_q";
  parameter Types.RotationalDampingConstant N_r "Linear yaw damping, N_r";
  parameter Types.QuadraticTranslationalDamping X_uu "Quadratic surge damping, X_u|u|";
  parameter Types.QuadraticTranslationalDamping Y_vv "Quadratic sway damping, Y_v|v|";
  parameter Types.QuadraticTranslationalDamping Z_ww "Quadratic heave damping, Z_w|w|";
  parameter Types.QuadraticRotationalDamping K_pp "Quadratic roll damping, K_p|p|";
  parameter Types.QuadraticRotationalDamping M_qq "Quadratic pitch damping, M_q|q|";
  parameter Types.QuadraticRotationalDamping N_rr "Quadratic yaw damping, N_r|r|";
  Interfaces.RealInput nu_r[6] "Velocity relative to the water, nu - nu_c";
  Interfaces.RealOutput tau[6] "Load -D(nu_r)*nu_r on the vehicle";
protected
  final parameter Real linear[6] = {X_u, Y_v, Z_w, K_p, M_q, N_r} "Linear damping derivatives";
  final parameter Real quadratic[6] = {X_uu, Y_vv, Z_ww, K_pp, M_qq, N_rr} "Quadratic damping derivatives";
equation
  for i in 1:6 loop
    tau[i] = (linear[i] + quadratic[i]*noEvent(abs(nu_r[i])))*nu_r[i];
  end for;
  annotation(Documentation(info="<html>
<p>Thesis §2.3.5 (Fossen 1994 eq. 2.126 with the diagonal simplification):
D(&nu;<sub>r</sub>) = -diag(X<sub>u</sub> + X<sub>u|u|</sub>|u<sub>r</sub>|, &hellip;,
N<sub>r</sub> + N<sub>r|r|</sub>|r<sub>r</sub>|), so the load is
&tau;<sub>i</sub> = (L<sub>i</sub> + Q<sub>i</sub>|&nu;<sub>r,i</sub>|)&nu;<sub>r,i</sub> with the
(negative) SNAME derivatives L, Q. Same as the thesis code, appendix E.3. |.| is
<code>noEvent(abs(.))</code>.</p>
</html>"));
end Damping;
