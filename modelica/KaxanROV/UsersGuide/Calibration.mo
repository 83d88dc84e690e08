within KaxanROV.UsersGuide;
class Calibration "Calibration to the thesis' controller tables 4.1-4.4 and 5.1-5.3 (kaxan calibrate)"
  annotation(Documentation(info="<html>
<p>The thesis does not publish the hydrodynamic coefficients of its C# plant; what is left of
them is its controller tables: depth steps (tables 4.1-4.4) and heading hold (tables 5.1-5.3).
This chapter says what those tables tell about the plant, how the coefficients are fitted to
them (<code>kaxan calibrate</code>, <code>runner/sweep/calibrate.py</code>), the result, and what
they cannot tell. The achieved tables, beside the thesis, are in <code>sweeps/RESULTS.md</code>.</p>

<h4>1. What the tables say about the plant</h4>
<p><b>No dead band on thruster 3.</b> In table 5.1 (heading P controller, V1 = V2 = 2.5 V,
&psi;<sub>d</sub> = &psi;(0) = 5&deg;) K<sub>p</sub>&middot;|stationary error| is the same for
every K<sub>p</sub>: 100 &times; 0.4542&deg; = 1000 &times; 0.0454&deg; = 0.79 V, the voltage thruster 3
holds against the yaw moment of thrusters 1 and 2, (0.215 - 0.175) m &times; 11.49 N = 0.46 N&middot;m
(matrix_f_2_tau, eq. 3.13 at 2.5 V). Balancing it takes F<sub>3</sub> = 3.40 N: 1.53 V on the
datasheet curve (dead band 0.75 V), 0.77 V on the curve shifted to start at 0 V. The thesis'
loop responds from 0 V. With the shifted curve (<code>thruster3_deadband</code> = 0) the model's
stationary errors are 0.4410&deg; ... 0.0441&deg;, 3 % below the thesis' (its F<sub>3</sub> is 5 %
larger than what the printed curves give; the rest of the yaw loop does not change statics).
Thrusters 1 and 2 keep the datasheet dead band: shifted, they would give 29.6 N at 2.5 V and
twice the stationary error.</p>
<p><b>No dead band on thruster 4.</b> Table 4.2's overshoot falls to 1.3e-5 % and -2.3e-5 % at
K<sub>d</sub> = 80 and 100, with rise times of 16.2 s and &quot;never&quot;: an overdamped linear
approach. With the datasheet dead band the PD output coasts through |V<sub>4</sub>| &lt; 0.75 V and the
model creeps 0.23-0.35 % past Z<sub>d</sub> for every K<sub>d</sub> &ge; 70; with
<code>thruster4_deadband</code> = 0 that creep is gone.</p>
<p><b>Yaw: small inertia, large linear damping.</b> The undershoot/stationary-error ratio of
table 5.1 (1.10 at K<sub>p</sub> = 250, 1.34 at 1000) is the peak of a second-order loop with
damping ratio &asymp; 0.59 and 0.33, i.e. &zeta; &prop; K<sub>p</sub><sup>-1/2</sup> as for
J r&#775; = -d r + b V<sub>3</sub>; with the thruster gain b fixed by the curve and lever
(0.135 m &times; 4.35 N/V) this gives J = I<sub>z</sub> - N<sub>r&#775;</sub> &asymp; 5.5 kg&middot;m<sup>2</sup>
and d = -N<sub>r</sub> &asymp; 30 N&middot;m&middot;s, not the 24.6 and 1.3 of the box estimate
(<code>ParameterEstimation</code>), whose yaw rang with 2.5-3 times the thesis' undershoot.</p>
<p><b>Roll and pitch do not ring.</b> The heading runs have only the coupling of roll and
pitch into &psi; (C(&nu;)&nu; and J<sub>2</sub>, eq. 2.9), but table 5.2-5.3's &plusmn;0.005&deg;
&quot;no error&quot; band is narrow enough for it: with the box estimates' light damping the pitch set
off by thrusters 1 and 2 (r<sub>z</sub> = -0.1 m) rings for the whole 25 s, the heading keeps a
0.05 % overshoot for every K<sub>i</sub> and the thesis' no-error times are missed by up to
0.6 s. The tables bound the damping from below but do not pin it (a free fit of K<sub>p</sub>
runs to its bound with a 1-&sigma; of 8 N&middot;m&middot;s); the thesis calls the KAXAN
&quot;a very stable ROV&quot; (§2.2). Roll and pitch therefore get critical damping, damping ratio 1 of
(I - K<sub>p&#775;</sub>)&phi;&#776; - K<sub>p</sub>&phi;&#775; + W&middot;BG<sub>z</sub>&phi; = 0:
K<sub>p</sub> = -2&radic;((I<sub>x</sub> - K<sub>p&#775;</sub>) W BG<sub>z</sub>) = <b>-66.23</b>,
M<sub>q</sub> = -2&radic;((I<sub>y</sub> - M<sub>q&#775;</sub>) W BG<sub>z</sub>) = <b>-97.95 N&middot;m&middot;s</b>.</p>
<p><b>Table 4.1's settling step.</b> The P controller's settling time drops from 10.98 s
(K<sub>p</sub> = 60) to 9.59 s (65) with rise time and overshoot unchanged: the swing back after
the 13 % overshoot (<code>metrics.rebound</code>) passes the -5 % band edge for K<sub>p</sub>
&le; 60 (the response leaves the band and settles on its return) and stays inside for
K<sub>p</sub> &ge; 65. The rebound changes by only 0.01 % of Z<sub>d</sub> (0.5 mm) between the two
gains, so this pins the heave damping to within about 0.1 N&middot;s/m, given the model.</p>

<h4>2. Method (<code>kaxan calibrate</code>)</h4>
<p>The fit runs the table sweeps themselves (<code>sweeps/table_4_*.toml</code>,
<code>table_5_*.toml</code>: the conditions of <code>sweeps/RESULTS.md</code>, one extracted FMU
reset between runs) at a 10 ms communication step (the FMU's error-controlled solver,
tolerance 1e-6, integrates inside each step; the metrics interpolate crossing times and agree
with the specs' 1 ms to about 0.001 s) and minimises the sum of squared weighted residuals
(model - thesis)/&sigma; with <code>scipy.optimize.least_squares</code> (trf, bounds, fixed starting
point, no randomness). &sigma; is the acceptance tolerance: heading undershoot 5 % of the thesis
value, heading overshoot 0.05 %-points, no-error time 0.2 s; depth rise / settling / overshoot
0.11 s / 0.24 s / 0.34 %-points (the mean misfit the previous heave calibration reached on table
4.4). Two fits, run in this order:</p>
<ul>
<li><b>heading</b>: I<sub>z</sub> and N<sub>r</sub> to tables 5.1-5.3 (55 residuals: undershoots,
overshoots, no-error times). N<sub>r&#775;</sub> only adds to I<sub>z</sub> in yaw; it takes the
potential-flow ellipsoid value -2.0 kg&middot;m<sup>2</sup>, the lower bound of
<code>ParameterEstimation</code> §3 (with the strip-theory -9.9 no I<sub>z</sub> &ge; 0 fits).
K<sub>p</sub>, M<sub>q</sub> held at critical damping.</li>
<li><b>depth</b>: Z<sub>w&#775;</sub>, Z<sub>w</sub>, Z<sub>w|w|</sub> to tables 4.1-4.4 (120
residuals: rise, settling, overshoot; table 4.3 with <code>pid_antiwindup = false</code>, the
thesis' plain integral), with the heading result held (the depth runs keep the heading hold
on). Left out, with the reason: the rise times and overshoots of table 4.2 at K<sub>d</sub> &ge;
70 (below). A settling time jumps by seconds when an extreme of the response crosses the band
edge, which a least-squares fit cannot follow: where the thesis' value shows its peak (overshoot
above or below 5 %) or, in table 4.1 for K<sub>p</sub> &ge; 20, its rebound on the other side of the
edge than the model's, the residual is the distance of the model's extreme from the edge
instead.</li>
</ul>
<p>Uncertainties are cov = s<sup>2</sup>(J<sup>T</sup>J)<sup>-1</sup> with the Jacobian J of the
weighted residuals at the optimum and s<sup>2</sup> = &Sigma;r<sup>2</sup>/(n - p): the thesis values are
deterministic outputs, so this is the scatter of the misfit, i.e. how well the tables pin each
parameter given this model structure.</p>

<h4>3. Result (<code>kaxan calibrate</code>, 5 min on one core)</h4>
<pre>fit 'heading': 55 residuals, sum r^2 6.412 at the start -> 5.129
  Iz      3.391  +- 0.091 kg.m2      (I_z - N_rdot = 5.39 kg.m2)
  N_r   -28.75   +- 0.45  N.m.s/rad  correlation(Iz, N_r) = -0.868
fit 'depth': 120 residuals, sum r^2 3448 at the start -> 43.9
  Z_wdot -83.58  +- 0.009 kg
  Z_w    -85.65  +- 0.16 N.s/m       correlation(Z_wdot, Z_w) = -0.018
  Z_ww   -10.0   +- 0.05 N.s2/m2     at its bound; correlation(Z_w, Z_ww) = -0.937
held: N_rdot = -2.0, K_p = -66.23, M_q = -97.95 (damping ratio 1 with z_B = -0.1 m)</pre>
<p>I<sub>z</sub> and N<sub>r</sub> trade (-0.87): a heavier yaw is matched by more damping. The
heave fit wants a nearly linear drag as before (the quadratic term sits at the bound that keeps
C<sub>D</sub>A &ge; 0.02 m<sup>2</sup>, and trades almost one to one with the linear one).
Achieved (sweeps at 1 ms, <code>sweeps/RESULTS.md</code>), |model - thesis|:</p>
<ul>
<li>table 5.1 undershoot within 0.6 % of the thesis for every K<sub>p</sub> (was 2.3-3&times;);</li>
<li>tables 5.2-5.3 overshoot within 0.012 %-points; no-error time within 0.17 s in table 5.2
(K<sub>i</sub> = 50) and 0.11 s in table 5.3 (K<sub>d</sub> = 80: 3.65 vs 3.539 s,
its overshoot 0.114 % leaves the band as the thesis' does); undershoot within 0.9 % (5.2) and
3.3 % (5.3: the model's undershoot falls a little faster with K<sub>d</sub>);</li>
<li>table 4.1 settling within 0.06 s for every K<sub>p</sub> (was 1.7 s off for 30-60), rise within
0.04 s, overshoot within 0.18 %-points;</li>
<li>tables 4.2 and 4.3 (plain integral): mean |difference| rise 1.39 / 0.054 s, settling 0.049 /
0.089 s, overshoot 0.079 / 0.21 %-points (was 1.72 / 0.037, 0.081 / 0.91, 0.41 / 0.55): better
except table 4.3's rise time, 0.017 s worse (see §4);</li>
<li>table 4.4 mean |difference| rise 0.08 s, settling 0.08 s, overshoot 0.24 %-points (was 0.11,
0.24, 0.34; new/3 m overshoots 5.07 % against 5.16 %, settles at 5.62 s against 5.71 s);
largest: old/1 m overshoot +1.0 %-points, 20 m rise +0.27 s;</li>
<li>test mode (§3.6.5): &psi; within &plusmn;0.003&deg; after 5 s (was &plusmn;0.27&deg;).</li>
</ul>

<h4>4. What is not reached, and why</h4>
<ul>
<li><b>Table 4.2, K<sub>d</sub> &ge; 70</b>: the model keeps a 0.04 % overshoot and rises in 10.6 /
12.1 / 14.9 s where the thesis has 0.0178 / 1e-5 / -2e-5 % and 10.59 / 16.2 / &quot;never&quot; (with
BG = 5 cm: 0.08 %, 10.4 / 11.5 / 13.9 s). With
V1 = V2 = 2.5 V the vehicle moves ahead at 0.32 m/s pitched 2.5&deg; nose down (thrusters 1 and 2 are
0.1 m above the CG) and so sinks; a PD (K<sub>i</sub> = 0) holds depth against that only with a
steady offset. The thesis' responses have none (&quot;by special reasons of the system it does not
present a steady error state&quot;, §4.3). With V1 = V2 = 0 the model reproduces those rows (rise
16.19 s and never, overshoot 0.000 %); chapter 4 does not say at which voltage thrusters 1
and 2 ran.</li>
<li><b>Table 5.1 stationary error</b>: 3 % below the thesis' (above).</li>
<li><b>Rise times at Z<sub>d</sub> = 5 m</b> (tables 4.1-4.3) are all about 0.05 s early while the
20 m rows of table 4.4 are 0.22 s late: the model's descent at full thrust is a little slower at
depth than the thesis', the compromise of one linear-plus-quadratic heave drag.</li>
</ul>

<h4>5. The centre of buoyancy</h4>
<p>z<sub>B</sub> is not identified by any table: the heading and depth runs pitch by 2.5&deg; at
most. At full ahead (V1 = V2 = 5 V, 207 N) with depth hold on, BG = 5 cm (the first estimate,
<code>ParameterEstimation</code> §1) settles at 1.07 m/s pitched <b>37&deg; nose down</b> (the depth
hold's thruster 4, pushing up 2.2 cm aft of the CG, adds to the thrusters' 20.7 N&middot;m);
BG = 10 / 20 / 30 cm give 13&deg; / 6&deg; / 4&deg; (critical damping recomputed). The thesis'
remark that the KAXAN is &quot;a very stable ROV&quot; that never nears &theta; = &plusmn;90&deg; (§2.2)
holds for any BG above 2 cm, so it does not pin z<sub>B</sub>; but 37&deg; at full ahead is hardly
&quot;very stable&quot; (a trainee's front camera would look at the seabed at full speed), and table
4.2's sinking-free responses (§4) also point to a larger BG. The library therefore uses
<b>BG = 10 cm (z<sub>B</sub> = -0.1 m)</b>: 20 % of the height, the foam block on top of an open
frame; with it the fit above gives the same yaw and heave values within their 1-&sigma;, the test
mode's heading stays within 0.003&deg; after 5 s, and full ahead settles at <b>13.1&deg; nose down</b>
(u = 1.065 m/s). Pinning it takes a measurement: an
inclining test (a known moment and the heel it gives), the roll or pitch period of a free
decay (T = 2&pi;&radic;((I - K<sub>p&#775;</sub>)/(W BG))), or the CG/CB of the vehicle's CAD model.
Changing z<sub>B</sub> changes the critical K<sub>p</sub>, M<sub>q</sub>; run <code>kaxan calibrate
--write</code> and <code>kaxan build</code> after it.</p>
</html>"));
end Calibration;
