within KaxanROV.Control;
block Autopilot "The thesis' depth and heading PIDs as a controller of their own (Interfaces.Controller)"
  extends Interfaces.Controller;
  parameter Types.DepthProportionalGain depth_Kp(min = 0, max = 1e4) = Data.kaxan.depthKp "Depth PID proportional gain (thesis 'new', table 4.4)";
  parameter Types.DepthIntegralGain depth_Ki(min = 0, max = 1e4) = Data.kaxan.depthKi "Depth PID integral gain";
  parameter Types.DepthDerivativeGain depth_Kd(min = 0, max = 1e4) = Data.kaxan.depthKd "Depth PID derivative gain";
  parameter Types.HeadingProportionalGain heading_Kp(min = 0, max = 1e5) = Data.kaxan.headingKp "Heading PID proportional gain (thesis §5.1)";
  parameter Types.HeadingIntegralGain heading_Ki(min = 0, max = 1e5) = Data.kaxan.headingKi "Heading PID integral gain (thesis §5.2)";
  parameter Types.HeadingDerivativeGain heading_Kd(min = 0, max = 1e5) = Data.kaxan.headingKd "Heading PID derivative gain (thesis §5.3)";
  parameter Types.Time pid_Tf(min = 1e-4, max = 10) = Data.kaxan.pidTf "Derivative filter time constant of both PIDs";
  parameter Types.Time pid_Ttrack(min = 1e-3, max = 100) = Data.kaxan.pidTtrack "Bumpless-transfer tracking time constant of both PIDs";
  parameter Types.Voltage pid_umax(min = 0, max = 5) = Data.kaxan.pidUmax "Output limit of both PIDs (thruster input range)";
  parameter Boolean pid_antiwindup = Data.kaxan.pidAntiWindup "= true, if both PIDs stop integrating while saturated (conditional integration); false = the thesis' plain integral";
  parameter Types.Position z_start(min = -1e4, max = 1e4) = 0 "Depth at t = 0 (start of the derivative filter: no kick)";
  parameter Types.Angle psi_start(min = -100, max = 100) = 0 "Heading at t = 0 (start of the derivative filter)";
  DepthHold depthControl(Kp = depth_Kp, Ki = depth_Ki, Kd = depth_Kd, Tf = pid_Tf, Ttrack = pid_Ttrack, umax = pid_umax, antiWindup = if pid_antiwindup then 1.0 else 0.0, zStart = z_start) "Depth hold on thruster 4 (thesis ch. 4)";
  HeadingHold headingControl(Kp = heading_Kp, Ki = heading_Ki, Kd = heading_Kd, Tf = pid_Tf, Ttrack = pid_Ttrack, umax = pid_umax, antiWindup = if pid_antiwindup then 1.0 else 0.0, psiStart = psi_start) "Heading hold on thruster 3 (thesis ch. 5)";
equation
  depthControl.depthRef = depth_ref;
  depthControl.z = z;
  depthControl.enable = if depth_hold then 1.0 else 0.0;
  depthControl.voltageManual = V4_pad;
  headingControl.headingRef = heading_ref;
  headingControl.psi = psi;
  headingControl.enable = if heading_hold then 1.0 else 0.0;
  headingControl.voltageManual = V3_pad;
  V1_cmd = V1_pad;
  V2_cmd = V2_pad;
  V3_cmd = headingControl.voltage;
  V4_cmd = depthControl.voltage;
  annotation(Documentation(info="<html>
<p>The vehicle's built-in holds (<code>Vehicles.Kaxan</code>'s <code>depthControl</code> and
<code>headingControl</code>) taken out as a controller: the same blocks, gains and defaults
(<code>Data.Kaxan</code>), fed by the vehicle's <code>z</code> and <code>psi</code> at the
communication points instead of inside its integrator. Thrusters 1 and 2 stay the pad's; with a
hold off its thruster is the pad's too (bumpless transfer as in <code>PID</code>).</p>
</html>"));
end Autopilot;
