within KaxanROV.Functions;
function smoothStep "C1 step from 0 (x <= 0) to 1 (x >= 1): 3x^2 - 2x^3 in between"
  input Real x "Position in the transition, 0..1 inside it";
  output Real y "0 for x <= 0, 1 for x >= 1, 3x^2 - 2x^3 in between (continuous with its slope)";
algorithm
  y := noEvent(if x <= 0 then 0.0 elseif x >= 1 then 1.0 else x*x*(3.0 - 2.0*x));
  annotation(Documentation(info="<html>
<p>The cubic Hermite \"smoothstep\": y and dy/dx are continuous everywhere, dy/dx = 0 at both
ends of the transition and at most 1.5 inside it. Used where a switch on a continuous value
would make the right-hand side of an ODE jump (<code>Control.PID</code>'s conditional
integration): without events (rumoca's FMI profile) an error-controlled integrator cannot step
over such a jump when the solution slides along the switching surface, and shrinks its steps
until it gives up (KaxanROV.UsersGuide.RumocaNotes).</p>
</html>"));
end smoothStep;
