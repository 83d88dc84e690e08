within KaxanROV.Functions;
function saturation "Clamp a value to [-limit, limit]"
  input Real u "Value";
  input Real limit "Positive limit";
  output Real y "min(max(u, -limit), limit)";
algorithm
  y := noEvent(if u > limit then limit elseif u < -limit then -limit else u);
  annotation(Documentation(info="<html>
<p>Symmetric saturation, used for the &plusmn;5 V control-voltage range of the Tecnadyne
thrusters (thesis §3.5.1) and for the PID output limit (thesis ch. 4). Written with
<code>noEvent</code> (rumoca's FMI profile has no state events).</p>
</html>"));
end saturation;
