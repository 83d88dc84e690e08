within KaxanROV.Control;
block HeadingHold "Heading hold: PID on the wrapped heading error drives the lateral thruster 3 (thesis ch. 5)"
  parameter Real Kp "Proportional gain, V/rad (thesis §5.1)";
  parameter Real Ki "Integral gain, V/(rad.s) (thesis §5.2)";
  parameter Real Kd "Derivative gain, V.s/rad (thesis §5.3)";
  parameter Types.Time Tf = 0.05 "Time constant of the derivative filter";
  parameter Types.Time Ttrack = 0.5 "Time constant of the bumpless-transfer tracking";
  parameter Types.Voltage umax = 5 "Output voltage limit";
  parameter Real antiWindup(min = 0, max = 1) = 1 "1 = conditional-integration anti-windup, 0 = plain integral (thesis)";
  parameter Types.Angle psiStart = 0 "Heading at t = 0";
  KaxanROV.Interfaces.RealInput headingRef "Desired heading psi_d, rad";
  KaxanROV.Interfaces.RealInput psi "Measured heading psi (not wrapped), rad";
  KaxanROV.Interfaces.RealInput enable "> 0.5: heading hold on";
  KaxanROV.Interfaces.RealInput voltageManual "Operator voltage for thruster 3, V";
  KaxanROV.Interfaces.RealOutput voltage "Control voltage for thruster 3, V";
  PID controller(Kp = Kp, Ki = Ki, Kd = Kd, Tf = Tf, Ttrack = Ttrack, umax = umax, antiWindup = antiWindup, yStart = psiStart) "Heading PID";
equation
  controller.e = Functions.wrapAngle(headingRef - psi);
  controller.y = psi;
  controller.enable = enable;
  controller.uManual = voltageManual;
  voltage = controller.u;
  annotation(Documentation(info="<html>
<p>Thesis §3.6.4 and ch. 5 with the gains K<sub>p</sub> = 250, K<sub>i</sub> = 300,
K<sub>d</sub> = 50 selected there. The lateral thruster 3 sits ahead of the centre of gravity
(r<sub>3x</sub> = 0.135 m), so a positive voltage (thrust to starboard) gives a positive yaw moment.</p>
<p><b>Fix with respect to the thesis:</b> the thesis uses &epsilon; = &psi;<sub>d</sub> - &psi;
unwrapped, so with &psi; = 350&deg; and &psi;<sub>d</sub> = 10&deg; it turns 340&deg; the long way,
and after full turns it unwinds them. Here &epsilon; = wrapAngle(&psi;<sub>d</sub> - &psi;) in
(-&pi;, &pi;]. The derivative term uses the unwrapped, continuous &psi;.</p>
</html>"));
end HeadingHold;
