within KaxanROV.Validation.MassSpringDamper;
model System "Signal-only top level of the benchmark, exported as fmus/MassSpringDamper.fmu"
  import KaxanROV.Types;
  parameter Integer controllerType(min=0, max=3) = 0 "0 = open loop (constant force), 1 = P, 2 = PI, 3 = PID";
  parameter Types.Mass m(min=1e-6) = 1 "Mass";
  parameter Types.TranslationalDampingConstant c(min=0) = 10 "Viscous damping coefficient";
  parameter Types.TranslationalSpringConstant k(min=0) = 20 "Spring stiffness";
  parameter Types.Force f = 50 "Constant force applied in open loop";
  parameter Types.Position x_d = 1 "Position set-point of the controllers";
  parameter Real Kp(unit="N/m", min=0) = 350 "Proportional gain";
  parameter Real Ki(unit="N/(m.s)", min=0) = 300 "Integral gain (used for PI and PID)";
  parameter Real Kd(unit="N.s/m", min=0) = 50 "Derivative gain (used for PID)";
  output Types.Position x "Position of the mass";
  output Types.Velocity v "Velocity of the mass";
  output Types.Acceleration a "Acceleration of the mass";
  output Types.Force F "Force on the mass";
  Plant plant(m=m, c=c, k=k) "Mass-spring-damper";
  Controller controller(
    f = if controllerType == 0 then f else 0.0,
    Kp = if controllerType >= 1 then Kp else 0.0,
    Ki = if controllerType >= 2 then Ki else 0.0,
    Kd = if controllerType == 3 then Kd else 0.0) "Force controller, gains selected by controllerType";
equation
  controller.x_d = x_d;
  controller.x = plant.x;
  controller.v = plant.v;
  plant.F = controller.F;
  x = plant.x;
  v = plant.v;
  a = plant.a;
  F = controller.F;
  annotation(experiment(StartTime=0, StopTime=5, Interval=0.01, Tolerance=1e-10),
    Documentation(info="<html>
<p>Plant and controller wired together with plain inputs/outputs, in the MSL
<code>DirectMass</code>-wrapper spirit, so the FMU exposes only the benchmark's parameters
and signals. Compare x, v, a, F with thesis tables 3.1&ndash;3.15 (<code>kaxan msd</code>).</p>
</html>"));
end System;
