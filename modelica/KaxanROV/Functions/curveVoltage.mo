within KaxanROV.Functions;
function curveVoltage "Voltage at which a thruster's datasheet curve is read, for a dead band narrower than the datasheet's"
  input Real V "Applied control voltage, V";
  input Real deadBand "Dead band of this thruster: no thrust for |V| < deadBand, V (0 ... datasheetDeadBand)";
  input Real datasheetDeadBand = 0.75 "Dead band of the datasheet curve (thesis tables 3.16-3.20), V";
  output Real Vcurve "Voltage at which the datasheet curve is read, V";
protected
  Real shift = datasheetDeadBand - deadBand "How far the curve is shifted towards 0 V, V";
algorithm
  Vcurve := noEvent(if abs(V) < deadBand then 0.0 elseif V > 0 then V + shift else V - shift);
  annotation(Documentation(info="<html>
<p>The datasheet curves of thesis §3.5 start at &plusmn;0.75 V (tables 3.16-3.20). A thruster
with a narrower dead band d reads the same curve shifted by 0.75 - d towards 0 V:
V<sub>curve</sub> = 0 for |V| &lt; d, else V + sign(V)&middot;(0.75 - d). So d = 0.75 is the
datasheet (V<sub>curve</sub> = V) and d = 0 the curve shifted to start at 0 V. The curve
functions clamp V<sub>curve</sub> to &plusmn;5 V, so a shifted curve reaches its full (5 V)
thrust at 5 - (0.75 - d) V and stays there: the maximum thrust is the datasheet's either way.</p>
<p>Why the option exists: the thesis' tables 5.1-5.3 and 4.2 are reproduced only without a
dead band on thrusters 3 and 4 (<code>UsersGuide.Calibration</code>).</p>
</html>"));
end curveVoltage;
