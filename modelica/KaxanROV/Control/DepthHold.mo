within KaxanROV.Control;
block DepthHold "Depth hold: PID on the depth error drives the vertical thruster 4 (thesis ch. 4)"
  parameter Real Kp "Proportional gain, V/m (thesis 'new' controller, table 4.4)";
  parameter Real Ki "Integral gain, V/(m.s)";
  parameter Real Kd "Derivative gain, V.s/m";
  parameter Types.Time Tf = 0.05 "Time constant of the derivative filter";
  parameter Types.Time Ttrack = 0.5 "Time constant of the bumpless-transfer tracking";
  parameter Types.Voltage umax = 5 "Output voltage limit";
  parameter Real antiWindup(min = 0, max = 1) = 1 "1 = conditional-integration anti-windup, 0 = plain integral (thesis)";
  parameter Types.Position zStart = 0 "Depth at t = 0";
  KaxanROV.Interfaces.RealInput depthRef "Desired depth Z_d (NED z, positive down), m";
  KaxanROV.Interfaces.RealInput z "Measured depth z, m";
  KaxanROV.Interfaces.RealInput enable "> 0.5: depth hold on";
  KaxanROV.Interfaces.RealInput voltageManual "Operator voltage for thruster 4, V";
  KaxanROV.Interfaces.RealOutput voltage "Control voltage for thruster 4, V";
  PID controller(Kp = Kp, Ki = Ki, Kd = Kd, Tf = Tf, Ttrack = Ttrack, umax = umax, antiWindup = antiWindup, yStart = zStart) "Depth PID";
equation
  controller.e = depthRef - z;
  controller.y = z;
  controller.enable = enable;
  controller.uManual = voltageManual;
  voltage = controller.u;
  annotation(Documentation(info="<html>
<p>Thesis §3.6.4: &epsilon; = Z<sub>d</sub> - z, the output drives the vertical Tecnadyne 540
(thruster 4; positive voltage pushes down, +z). The KAXAN's gains (<code>Data.Kaxan</code>) are the thesis' 'new' ones,
K<sub>p</sub> = 65, K<sub>i</sub> = 0, K<sub>d</sub> = 30 (§4.4); the 'old' gains of [12] are
100/0/10.</p>
</html>"));
end DepthHold;
