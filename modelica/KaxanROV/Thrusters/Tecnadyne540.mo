within KaxanROV.Thrusters;
block Tecnadyne540 "Tecnadyne 540 thruster: control voltage -> thrust, static curve of thesis §3.5.2 with optional first-order lag"
  parameter Types.Time T = 0 "Time constant of the first-order thrust lag (0 = static thruster)";
  parameter Types.Voltage deadBand(min = 0, max = 0.75) = 0.75 "Dead band: no thrust for |V| < deadBand (0.75 = datasheet; 0 = curve shifted to start at 0 V)";
  Interfaces.RealInput voltageCommand "Control voltage command, V (saturated to +-5 V)";
  Interfaces.RealOutput voltage "Applied control voltage after saturation to +-5 V";
  Interfaces.RealOutput F "Thrust along the thruster axis, N";
  Types.Force F_static "Static thrust of the curve at the applied voltage";
  Types.Force F_lag(start = 0.0, fixed = true) "Lagged thrust (state; only used if T > 0)";
protected
  final parameter Real lagRate(unit = "1/s") = if T > 0 then 1/T else 0.0 "1/T, or 0 for the static thruster";
  final parameter Real lagWeight = if T > 0 then 1.0 else 0.0 "1 if the lag is used, else 0";
equation
  voltage = Functions.saturation(voltageCommand, 5.0);
  F_static = Functions.tecnadyne540(Functions.curveVoltage(voltage, deadBand));
  der(F_lag) = lagRate*(F_static - F_lag);
  F = lagWeight*F_lag + (1.0 - lagWeight)*F_static;
  annotation(Documentation(info="<html>
<p>Tecnadyne model 540, used for thruster 3 (lateral, sway/yaw) and thruster 4 (vertical, heave). The static curve is
<code>Functions.tecnadyne540</code> (thesis §3.5.2, exactly the thesis' Matlab code: &plusmn;5 V
saturation, &plusmn;0.75 V dead band), read at the voltage
<code>Functions.curveVoltage(voltage, deadBand)</code>:</p>
<ul>
<li><code>deadBand</code> = 0.75 V: the datasheet behaviour, no thrust for |V| &lt; 0.75 V;</li>
<li><code>deadBand</code> = 0: the curve shifted by 0.75 V to start at 0 V (full thrust from
4.25 V on); what the thesis' C# plant evidently used on thrusters 3 and 4, and the default
there (<code>Data.Kaxan.deadBand</code>, <code>UsersGuide.Calibration</code>);</li>
<li>values in between: a dead band of that width, the curve shifted by the rest.</li>
</ul>
<p>If T &gt; 0 the thrust follows with
dF/dt = (F<sub>static</sub> - F)/T (the thesis uses static thrusters, T = 0, the default).</p>
<p>The lag is switched by parameter-dependent weights rather than an <code>if</code> on T around
the equations, so that T stays a tunable parameter in the rumoca FMU (a structural
<code>if</code> would be fixed at translation).</p>
</html>"));
end Tecnadyne540;
