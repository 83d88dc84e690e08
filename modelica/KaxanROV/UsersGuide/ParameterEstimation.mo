within KaxanROV.UsersGuide;
class ParameterEstimation "Derivation of the default parameters (geometry, first principles, published open-frame ROVs)"
  annotation(Documentation(info="<html>
<p>Published for the KAXAN (thesis §2.5): <b>m = 108 kg</b>, envelope <b>L &times; B &times; H =
1.1 &times; 0.65 &times; 0.5 m</b>, four Tecnadyne thrusters and their positions (the thesis'
<code>matrix_f_2_tau</code>, §3.6.3). Inertias, added mass, damping and the centre of buoyancy
were computed at CIDESI but are not published; the defaults below are estimates. Numbers:
&rho; = 1025 kg/m<sup>3</sup>, g = 9.81 m/s<sup>2</sup>, SNAME signs (derivatives negative).</p>

<h4>1. Hydrostatics</h4>
<p>Neutrally buoyant (thesis §2.3.4, \"like the KAXAN, W = B\"): &nabla; = m/&rho; =
0.10537 m<sup>3</sup>, W = B = 1059.5 N. r<sub>G</sub> = 0 (body origin at the centre of gravity,
thesis §2.3.5). Centre of buoyancy above it: <b>z<sub>B</sub> = -0.1 m</b> (20 % of the height;
the foam block of an open-frame ROV is on top, the thesis calls the KAXAN \"very stable\"; the
first estimate, 10 %, pitched the vehicle 37&deg; at full ahead, <code>Calibration</code> §5).
Righting moment W&middot;BG = 106 N&middot;m/rad; with the inertias below the undamped roll and pitch periods are
2&pi;&radic;((I<sub>x</sub>-K<sub>p&#775;</sub>)/(W BG)) = 2.0 s and 2.9 s. No thesis table identifies
z<sub>B</sub> (<code>Calibration</code> §5: what it gives at full ahead, what would pin it).</p>

<h4>2. Rigid-body inertia (uniform solid box)</h4>
<p>I<sub>x</sub> = m(B<sup>2</sup>+H<sup>2</sup>)/12 = 108&middot;(0.4225+0.25)/12 = <b>6.05 kg&middot;m<sup>2</sup></b>,
I<sub>y</sub> = m(L<sup>2</sup>+H<sup>2</sup>)/12 = <b>13.14</b>, I<sub>z</sub> = m(L<sup>2</sup>+B<sup>2</sup>)/12 =
14.69 (replaced: <code>Calibration</code> fits I<sub>z</sub> = <b>3.391</b> to tables 5.1-5.3);
products of inertia 0 (three planes of symmetry, §2.3.5). A frame with all mass on
its edges would give about 2-3 times more; the payload (electronics housing, thrusters, foam) is
spread through the envelope, so the solid box is used.</p>

<h4>3. Added mass</h4>
<p><i>Potential-flow bound.</i> The ellipsoid inscribed in the envelope (semi-axes a = 0.55,
b = 0.325, c = 0.25 m, &rho;&nabla;<sub>e</sub> = 191.9 kg) has Lamb's coefficients
&alpha;<sub>0</sub> = 0.3586, &beta;<sub>0</sub> = 0.7012, &gamma;<sub>0</sub> = 0.9402
(&alpha;<sub>0</sub> = abc&int;d&lambda;/((a<sup>2</sup>+&lambda;)&Delta;), ...; Fossen 1994 §2.4.1 / Imlay 1961),
k<sub>i</sub> = &alpha;<sub>0</sub>/(2-&alpha;<sub>0</sub>) = 0.218, 0.540, 0.887, i.e. added masses
41.9 / 103.6 / 170.2 kg in surge / sway / heave.</p>
<p><i>Open frame.</i> Water flows through an open frame, and measured open-frame ROVs have nearly
equal surge and sway added mass (NTNU Minerva, 460 kg: 293 / 302 / 326 kg = 0.64 / 0.66 / 0.71 m;
BlueROV2 Heavy, 13.5 kg: 6.4 / 7.1 / 18.7 kg = 0.47 / 0.53 / 1.39 m). The ellipsoid's 2.5:1
sway/surge ratio would also create a Munk yaw moment (Y<sub>v&#775;</sub> - X<sub>u&#775;</sub>)uv that,
with the lateral thruster's 0.135 m lever, makes the heading hold unstable at 2.5 V surge.
Surge and sway therefore take the mean of the two ellipsoid values:
<b>X<sub>u&#775;</sub> = Y<sub>v&#775;</sub> = -72.8 kg</b> (0.67 m, as Minerva).
Heave: ellipsoid value 170.2 kg as the starting point, calibrated to
<b>Z<sub>w&#775;</sub> = -83.58 kg</b> (0.78 m; Minerva 0.71 m; see <code>Calibration</code>).</p>
<p><i>Rotation (strip theory).</i> The translational added mass distributed uniformly over the
box: K<sub>p&#775;</sub> = -(A<sub>33</sub>B<sup>2</sup> + A<sub>22</sub>H<sup>2</sup>)/12 = <b>-4.3 kg&middot;m<sup>2</sup></b>,
M<sub>q&#775;</sub> = -(A<sub>33</sub>L<sup>2</sup> + A<sub>11</sub>H<sup>2</sup>)/12 = <b>-9.5</b>,
N<sub>r&#775;</sub> = -(A<sub>22</sub>L<sup>2</sup> + A<sub>11</sub>B<sup>2</sup>)/12 = -9.9
(0.71 / 0.72 / 0.67 of the rigid-body inertia, the same ratio as the translational terms). The
ellipsoid's rotational values (0.37 / 4.8 / 2.0 kg&middot;m<sup>2</sup>) are lower bounds; yaw takes
the bound, <b>N<sub>r&#775;</sub> = -2.0</b>, because tables 5.1-5.3 need I<sub>z</sub> - N<sub>r&#775;</sub>
= 5.4 kg&middot;m<sup>2</sup> (<code>Calibration</code>).</p>

<h4>4. Damping</h4>
<p><i>Quadratic</i>, f = -&frac12;&rho;C<sub>D</sub>A|U|U (thesis §2.3.3) with C<sub>D</sub> = 1.0 for
a bluff open frame (Hoerner; a plate is 1.2, a box 1.05):
X<sub>u|u|</sub> = -&frac12;&rho;C<sub>D</sub>BH = -512.5&middot;0.325 = <b>-166.6 N&middot;s<sup>2</sup>/m<sup>2</sup></b>,
Y<sub>v|v|</sub> = -512.5&middot;LH = <b>-281.9</b>; heave from the plan area LB = 0.715 m<sup>2</sup> would be
-366.4 but is calibrated (below). Rotation by integrating the strip drag of the faces,
&int;&frac12;&rho;C<sub>D</sub>|&omega;r|&omega;r&middot;r dA = &frac12;&rho;C<sub>D</sub>&omega;|&omega;|&middot;(width&middot;span<sup>4</sup>/32):
K<sub>p|p|</sub> = -512.5(LB<sup>4</sup> + LH<sup>4</sup>)/32 = <b>-4.25 N&middot;m&middot;s<sup>2</sup></b>,
M<sub>q|q|</sub> = -512.5(BL<sup>4</sup> + BH<sup>4</sup>)/32 = <b>-15.9</b>,
N<sub>r|r|</sub> = -512.5(HL<sup>4</sup> + HB<sup>4</sup>)/32 = <b>-13.2</b>.
Sanity: Minerva 292 / 584 / 635 / 84 / 148 / 100, BlueROV2 Heavy 141 / 217 / 190 / 1.2 / 0.5 / 1.5
&mdash; the KAXAN, in between in size, is in between.</p>
<p><i>Linear</i> (skin friction, small): the linear term equals the quadratic one at 0.1 m/s
(0.1 rad/s): X<sub>u</sub> = <b>-16.7 N&middot;s/m</b>, Y<sub>v</sub> = <b>-28.2</b> (and K<sub>p</sub> =
-0.43, M<sub>q</sub> = -1.6, N<sub>r</sub> = -1.3 N&middot;m&middot;s, replaced by <code>Calibration</code>:
roll and pitch critically damped, <b>K<sub>p</sub> = -66.23</b>, <b>M<sub>q</sub> = -97.95</b>, yaw
fitted, <b>N<sub>r</sub> = -28.75</b>); heave calibrated: <b>Z<sub>w</sub> = -85.65 N&middot;s/m</b>,
<b>Z<sub>w|w|</sub> = -10.0 N&middot;s<sup>2</sup>/m<sup>2</sup></b>.</p>

<h4>5. Thrusters and controllers</h4>
<p>Curves and positions exactly as the thesis (§3.5, §3.6.3; the default positions reproduce
<code>matrix_f_2_tau</code>); dead bands: the datasheet's 0.75 V on thrusters 1 and 2, none (the
curve shifted to start at 0 V) on thrusters 3 and 4, as the thesis' tables require
(<code>Calibration</code>). Depth gains 65/0/30 (ch. 4, 'new'), heading gains 250/300/50 (ch. 5),
output limit 5 V; derivative filter T<sub>f</sub> = 0.05 s and tracking time 0.5 s (design choices of this library);
static thrusters (T = 0) as in the thesis.</p>
</html>"));
end ParameterEstimation;
