within KaxanROV.Control;
block PID "PID with output limit, conditional-integration anti-windup, filtered derivative on the measurement and bumpless enable"
  parameter Real Kp = 1 "Proportional gain (output units per error unit)";
  parameter Real Ki = 0 "Integral gain (output units per error unit and second)";
  parameter Real Kd = 0 "Derivative gain (output units times second per measurement unit)";
  parameter Types.Time Tf(min = 1e-6) = 0.05 "Time constant of the first-order derivative filter";
  parameter Types.Time Ttrack(min = 1e-6) = 0.5 "Time constant of the bumpless-transfer tracking and of the bias bleed-off when Ki = 0";
  parameter Real umax(min = 0) = 5 "Output limit, the output stays in [-umax, umax]";
  parameter Real antiWindup(min = 0, max = 1) = 1 "1 = conditional-integration anti-windup, 0 = plain integral as in the thesis";
  parameter Real manualLimit(min = 0) = 5 "Limit of the manual value (the thrusters' +-5 V input range)";
  parameter Real windupBand(min = 1e-9) = 0.05 "Width of the band above umax over which the anti-windup fades the integration out (output units)";
  parameter Real yStart = 0 "Measurement at t = 0 (start value of the derivative filter)";
  KaxanROV.Interfaces.RealInput e "Control error (reference - measurement, possibly wrapped)";
  KaxanROV.Interfaces.RealInput y "Measurement (for the derivative term)";
  KaxanROV.Interfaces.RealInput enable "Enable signal: > 0.5 = PID drives the output, else the manual value passes through";
  KaxanROV.Interfaces.RealInput uManual "Manual (operator) output used while disabled";
  KaxanROV.Interfaces.RealOutput u "Output: PID output limited to [-umax, umax], or the manual value limited to [-manualLimit, manualLimit]";
  Real I(start = 0.0, fixed = true) "Integral (and tracking) state";
  Real y_f(start = yStart, fixed = true) "Filtered measurement";
  Real D "Derivative term -Kd*der(y_f)";
  Real u_pid "Unlimited PID output Kp*e + I + D";
  Real uManualLimited "Manual value limited to [-manualLimit, manualLimit]";
  Real windupHold "Anti-windup weight: 0 = integrate, 1 = hold the integral (smooth in u_pid)";
protected
  final parameter Real bleed = if Ki == 0 then 1.0 else 0.0 "1 if Ki = 0 (the transfer bias then bleeds off), else 0";
equation
  der(y_f) = (y - y_f)/Tf;
  D = -Kd*(y - y_f)/Tf;
  u_pid = Kp*e + I + D;
  uManualLimited = Functions.saturation(uManual, manualLimit);
  u = noEvent(if enable > 0.5 then Functions.saturation(u_pid, umax) else uManualLimited);
  windupHold = noEvent(if antiWindup > 0.5 and e > 0 then Functions.smoothStep((u_pid - umax)/windupBand)
    elseif antiWindup > 0.5 and e < 0 then Functions.smoothStep((-u_pid - umax)/windupBand) else 0.0);
  der(I) = noEvent(if enable > 0.5 then Ki*e*(1 - windupHold) - bleed*I/Ttrack
    else (uManualLimited - u_pid)/Ttrack);
  annotation(Documentation(info="<html>
<p>The controller of thesis §3.6.4 / ch. 4-5, u = K<sub>p</sub>&epsilon; + K<sub>i</sub>&int;&epsilon;
+ K<sub>d</sub>&epsilon;&#775; limited to &plusmn;5 V, made robust for an operator simulator
(fmus/KaxanROV.md):</p>
<ul>
<li><b>Derivative on the measurement</b> through a first-order filter:
dy<sub>f</sub>/dt = (y - y<sub>f</sub>)/T<sub>f</sub>, D = -K<sub>d</sub>(y - y<sub>f</sub>)/T<sub>f</sub>
&asymp; -K<sub>d</sub>&nbsp;dy/dt (no derivative kick on reference steps; for a constant
reference equal to K<sub>d</sub>&epsilon;&#775; of the thesis); y<sub>f</sub>(0) = y(0).</li>
<li><b>Limit</b>: u = clamp(u<sub>pid</sub>, -u<sub>max</sub>, u<sub>max</sub>).</li>
<li><b>Conditional-integration anti-windup</b>: while enabled, the integration stops when the
output is saturated and the error would drive it further into saturation (u<sub>pid</sub> &gt; u<sub>max</sub> and &epsilon; &gt; 0,
or u<sub>pid</sub> &lt; -u<sub>max</sub> and &epsilon; &lt; 0). The switch is smooth:
dI/dt = K<sub>i</sub>&epsilon;(1 - h), where the hold weight h = smoothStep((|u<sub>pid</sub>| - u<sub>max</sub>)/<code>windupBand</code>)
rises from 0 at the limit to 1 at <code>windupBand</code> (0.05 V) beyond it, so the integral winds up by at most
that band. A hard switch (dI/dt jumping between K<sub>i</sub>&epsilon; and 0) has no
solution an error-controlled integrator can follow while u<sub>pid</sub> slides along the limit
(heading hold with the lateral thruster saturated): without events its substeps shrink to
10<sup>-7</sup> s and it gives up (issue 12); the smooth switch is an ordinary, mildly stiff
equilibrium there (eigenvalue about -1.5K<sub>i</sub>|&epsilon;|/<code>windupBand</code>).
With <code>antiWindup</code> = 0 the integral always grows with K<sub>i</sub>&epsilon;, as in the
thesis' controller, whose wind-up during the saturated descent explains the large overshoots of
its table 4.3 (K<sub>i</sub> = 1: 10 %, K<sub>i</sub> = 5: 34 %).
If K<sub>i</sub> = 0, dI/dt additionally gets -I/T<sub>track</sub>, so a bias left by the
bumpless transfer bleeds off and the PD law of the thesis is recovered.</li>
<li><b>Enable with bumpless transfer</b>: while disabled the output is the manual value (limited
to the thrusters' &plusmn;5 V, <code>manualLimit</code>, independent of <code>umax</code>) and I tracks it, dI/dt = (u<sub>manual</sub> - u<sub>pid</sub>)/T<sub>track</sub>, so when the hold is
switched on the PID output starts near the operator's voltage.</li>
</ul>
<p>I(0) = 0. The enable signal is Real (&gt; 0.5 = on) because rumoca 0.10.2 does not accept a
Boolean connector fed by an input.</p>
</html>"));
end PID;
