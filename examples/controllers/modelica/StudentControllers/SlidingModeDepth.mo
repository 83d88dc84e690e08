within StudentControllers;
block SlidingModeDepth "Depth by a sliding-mode law with a boundary layer, heading by the thesis' PID"
  extends KaxanROV.Control.Interfaces.Controller;
  parameter Real lambda(unit = "1/s", min = 1e-3) = 0.8 "Slope of the sliding surface s = lambda*e - w: how fast the depth error decays on it";
  parameter KaxanROV.Types.Velocity phi(min = 1e-4) = 0.05 "Width of the boundary layer around s = 0 (tanh instead of sign: no chattering)";
  parameter KaxanROV.Types.Voltage umax(min = 0, max = 5) = 5 "Output limit of thruster 4";
  parameter KaxanROV.Types.HeadingProportionalGain heading_Kp = 250 "Heading PID proportional gain (thesis §5.1)";
  parameter KaxanROV.Types.HeadingIntegralGain heading_Ki = 300 "Heading PID integral gain (thesis §5.2)";
  parameter KaxanROV.Types.HeadingDerivativeGain heading_Kd = 50 "Heading PID derivative gain (thesis §5.3)";
  parameter KaxanROV.Types.Angle psi_start = 0 "Heading at t = 0 (start of the PID's derivative filter)";
  KaxanROV.Types.Position e "Depth error Z_d - z";
  KaxanROV.Types.Velocity s "Sliding variable lambda*e - w (w: heave velocity, down)";
  KaxanROV.Control.HeadingHold headingControl(Kp = heading_Kp, Ki = heading_Ki, Kd = heading_Kd, psiStart = psi_start) "The thesis' heading hold on thruster 3";
equation
  e = depth_ref - z;
  s = lambda*e - w;
  // far from the surface s = 0 the thruster pushes with all it has; inside the boundary layer the
  // law is linear, so the vehicle slides along s = 0: e decays as exp(-lambda t), whatever the
  // heave damping and added mass are (the robustness a PID lacks)
  V4_cmd = if depth_hold then umax*tanh(s/phi) else V4_pad;
  headingControl.headingRef = heading_ref;
  headingControl.psi = psi;
  headingControl.enable = if heading_hold then 1.0 else 0.0;
  headingControl.voltageManual = V3_pad;
  V3_cmd = headingControl.voltage;
  V1_cmd = V1_pad;
  V2_cmd = V2_pad;
  annotation(experiment(StopTime = 25, Interval = 0.01, Tolerance = 1e-6), Documentation(info="<html>
<p>Sliding-mode control (Slotine and Li, <i>Applied Nonlinear Control</i>, 1991, ch. 7; Fossen 2011,
§12.6) of the depth: the sliding surface s = &lambda;e - w with e = Z<sub>d</sub> - z, and
V<sub>4</sub> = u<sub>max</sub> tanh(s/&phi;). Off the surface the vertical thruster saturates
towards it; on it the depth error decays with time constant 1/&lambda; (1.25 s), which makes the
response nearly independent of the heave coefficients a PID is tuned to. The heading stays the
thesis' PID.</p>
</html>"));
end SlidingModeDepth;
