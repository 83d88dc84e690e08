within KaxanROV.Validation;
package MassSpringDamper "Thesis §3.4 mass-spring-damper, open loop and under P, PI or PID control"
  annotation(Documentation(info="<html>
<p>The benchmark the thesis uses to validate its C# integrator against Simulink and the exact
solution (§3.4, eq. 3.2&ndash;3.12, tables 3.1&ndash;3.15):</p>
<pre>  m x'' + c x' + k x = F,   x(0) = x'(0) = 0,   m = 1 kg, c = 10 N.s/m, k = 20 N/m</pre>
<p>Open loop, F = f = 50 N (eq. 3.7&ndash;3.9 give x(t) in closed form). Closed loop,
F = Kp e + Ki &int;e dt + Kd de/dt with e = x<sub>d</sub> &minus; x, x<sub>d</sub> = 1 m,
Kp = 350, Ki = 300, Kd = 50 (eq. 3.10&ndash;3.12). The set-point is constant from t = 0 on,
so de/dt = &minus;x' and the force at t = 0 is Kp x<sub>d</sub> = 350 N, as in the thesis'
'Real' column.</p>
<p><code>System</code> is the signal-only top level exported as
<code>fmus/MassSpringDamper.fmu</code>; <code>controllerType</code> selects
0 = open loop, 1 = P, 2 = PI, 3 = PID.</p>
</html>"));
end MassSpringDamper;
