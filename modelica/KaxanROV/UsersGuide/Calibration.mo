within KaxanROV.UsersGuide;
class Calibration "Calibration of the heave coefficients to thesis table 4.4"
  annotation(Documentation(info="<html>
<p><b>Target.</b> Thesis table 4.4: depth steps Z<sub>d</sub> = 1, 3, 5, 10, 20 m from the surface with
the 'old' (K<sub>p</sub> = 100, K<sub>i</sub> = 0, K<sub>d</sub> = 10) and 'new' (65/0/30) depth
controllers; rise time, settling time (&plusmn;5 % of Z<sub>d</sub>) and overshoot (% of Z<sub>d</sub>).
Test conditions (ch. 4 and the test mode of §3.6.5): thrusters 1 and 2 at 2.5 V, depth-controller
output limited to &plusmn;5 V, 25 s record at 1 kHz; the heading hold is on with &psi;<sub>d</sub> = 0
(the platform's default; switching it off changes the numbers by &lt; 0.02 s).</p>
<p><b>Rise-time definition: 0&rarr;100 %</b> (time until z first reaches Z<sub>d</sub>). The table
forces it: for the new controller the rise time exceeds the settling time (Z<sub>d</sub> = 5 m: 6.79 s
vs 6.41 s; 1 m: 2.6 vs 2.4 s), which is only possible if the rise time waits for the set-point while
the 95 % band is entered earlier; and the rise time grows with Z<sub>d</sub> by &asymp; 0.94 s/m
between 10 and 20 m, i.e. the time to cover the distance at the terminal speed of the saturated
thruster (1.07 m/s at 101.6 N).</p>
<p><b>What the table says about heave.</b> (i) Terminal speed 1.07 m/s at the 540's 101.6 N
(5 V); (ii) reaching 1 m in about 2.3 s at full thrust gives the inertia (m - Z<sub>w&#775;</sub> &asymp; 190 kg);
(iii) the overshoot is nearly independent of K<sub>p</sub> (table 4.1, 13.3-14.5 %), so the vehicle
stops mainly by damping, strongly also at low speed. A first-principles quadratic drag
(C<sub>D</sub> = 1 on 0.715 m<sup>2</sup>: Z<sub>w|w|</sub> = -366 N&middot;s<sup>2</sup>/m<sup>2</sup>) with the
ellipsoid added mass (-170 kg) gives a terminal speed of 0.5 m/s and rise times of 11.7 s (5 m) and
&gt; 25 s (20 m) &mdash; incompatible with the table. The thesis' (unpublished) heave model was thus
nearly linear in w.</p>
<p><b>Method.</b> Nelder-Mead on (Z<sub>w&#775;</sub>, Z<sub>w</sub>, Z<sub>w|w|</sub>) minimising the sum of
squared differences (s and %) over the 30 table entries, with a 1-DOF heave model (same thruster
curve and PID as the library, RK4 at 5 ms), within the bounds added mass 30-300 kg
(0.3-2.8 m; the open-frame range 0.47-1.39 m), -300 &le; Z<sub>w</sub> &le; 0,
-500 &le; Z<sub>w|w|</sub> &le; -10 N&middot;s<sup>2</sup>/m<sup>2</sup> (the quadratic term kept, C<sub>D</sub>A &ge; 0.02 m<sup>2</sup>).
Result: <b>Z<sub>w&#775;</sub> = -79.6 kg, Z<sub>w</sub> = -86.1 N&middot;s/m, Z<sub>w|w|</sub> = -10.0 N&middot;s<sup>2</sup>/m<sup>2</sup></b>
(cost 2.5). Forcing Z<sub>w|w|</sub> &le; -50 gives -64.9 / -50.7 / -50.0 with cost 19.8 (rise times
up to 0.6 s off), confirming that the data want a nearly linear damping; the quadratic bound is
active in both fits.</p>
<p><b>Achieved</b> with the full 6-DOF FMU (<code>kaxan table44</code>, fmus/KaxanROV.fmu,
CS at 1 ms, tolerance 1e-6):</p>
<pre>ctrl  Zd |  rise thesis/FMU  | settling thesis/FMU | overshoot thesis/FMU
old    1 |   2.32   2.28     |   5.60   5.53       |  29.34  29.84
old    3 |   4.63   4.57     |   7.27   7.20       |  16.57  16.20
old    5 |   6.63   6.59     |   9.27   9.17       |  11.27  10.77
old   10 |  11.38  11.44     |  13.47  13.34       |   6.00   5.60
old   20 |  20.74  21.08     |  19.80  20.11       |   3.02   2.81
new    1 |   2.60   2.56     |   2.40   2.36       |   3.74   3.86
new    3 |   4.81   4.76     |   5.71   4.47       |   5.16   4.77
new    5 |   6.79   6.76     |   6.41   6.36       |   4.01   3.58
new   10 |  11.53  11.61     |  10.90  10.95       |   2.27   1.93
new   20 |  20.89  21.25     |  19.80  20.11       |   1.15   0.98</pre>
<p>Mean |difference|: rise 0.11 s (max 0.36), settling 0.24 s (max 1.24 s: new/3 m, where the
thesis' overshoot 5.16 % is just outside the 5 % band and the model's 4.77 % just inside, so the
model settles at band entry), overshoot 0.34 %-points (max 0.50).</p>
<p><b>Out-of-sample check</b> (tables 4.1 and 4.2, Z<sub>d</sub> = 5 m, not used in the fit),
thesis (rise, settling, overshoot) | FMU:</p>
<pre>Table 4.1, Kd = 0:  Kp   5: 6.74 10.87 14.52 | 6.78 12.58 15.24
                    Kp  20: 6.63 11.37 13.24 | 6.59 11.37 12.77
                    Kp  65: 6.62  9.59 13.31 | 6.58  9.49 12.78
                    Kp 200: 6.62  9.59 13.35 | 6.58  9.50 12.82
Table 4.2, Kp = 65: Kd  10: 6.64  9.09 10.17 | 6.59  8.98  9.69
                    Kd  20: 6.68  8.50  7.07 | 6.64  8.35  6.62
                    Kd  40: 7.05  6.47  1.00 | 7.09  6.43  0.64
                    Kd  50: 8.30  6.60  0.18 | 8.12  6.58  0.44
                    Kd  70: 10.59 7.01  0.02 | 9.51  7.00  0.35
                    Kd 100: 25.1  7.78 -2e-5 | 11.86 7.75  0.32</pre>
<p>The trends (overshoot independent of K<sub>p</sub>, overshoot falling and rise time growing with
K<sub>d</sub>) are reproduced. For K<sub>d</sub> &ge; 70 the 0&rarr;100 % rise time is ill-conditioned:
the model keeps a 0.3 % creep overshoot and so reaches Z<sub>d</sub>, whereas the thesis' response
stays 2e-5 % below it and never 'rises' within 25 s.</p>
<p>Not calibrated (no thesis numbers for them): surge, sway and the rotational degrees of freedom.
For reference, the heading hold of <code>Examples.HeadingHold</code> (thesis ch. 5 conditions) shows an
undershoot of -6.4 % (thesis table 5.3, K<sub>d</sub> = 50: -2.58 %) and settles within a few seconds.</p>
</html>"));
end Calibration;
