within KaxanROV.Validation.MassSpringDamper;
model Controller "Constant force plus PID position control of the thesis' benchmark (eq. 3.10)"
  import KaxanROV.Types;
  parameter Types.Force f = 0 "Constant force added to the control law (50 N in open loop)";
  parameter Real Kp(unit="N/m", min=0) = 350 "Proportional gain";
  parameter Real Ki(unit="N/(m.s)", min=0) = 300 "Integral gain";
  parameter Real Kd(unit="N.s/m", min=0) = 50 "Derivative gain";
  input Types.Position x_d "Position set-point";
  input Types.Position x "Measured position";
  input Types.Velocity v "Measured velocity, the derivative of x";
  output Types.Force F "Force commanded to the plant";
  output Real integralError(unit="m.s", start=0, fixed=true) "Integral of the control error";
protected
  Types.Position e "Control error x_d - x";
equation
  e = x_d - x;
  der(integralError) = e;
  // de/dt = -v for a set-point held constant from t = 0: the thesis' 'Real' solution.
  F = f + Kp*e + Ki*integralError - Kd*v;
  annotation(Documentation(info="<html>
<p>F = f + Kp&middot;e + Ki&middot;&int;e&nbsp;dt + Kd&middot;de/dt, e = x<sub>d</sub> &minus; x
(thesis eq. 3.10). As in the thesis, P, PI and PID differ only in their gains (Ki = Kd = 0
for P, Kd = 0 for PI); open loop is all gains 0 with f = 50 N. The set-point does not move
after t = 0, so de/dt = &minus;v exactly: the derivative is taken from the measured velocity
instead of by differencing, which is what the thesis' exact ('Real') column assumes.</p>
</html>"));
end Controller;
