within KaxanROV;
package UsersGuide "User's guide: structure, parameter estimation, calibration, deviations from the thesis"
  annotation(Documentation(info="<html>
<p><b>KaxanROV</b> models CIDESI's KAXAN remotely operated vehicle as described in the thesis
<i>Towards the development of a virtual environment for operators training for the ROV KAXAN from
CIDESI</i> (called \"the thesis\" below) and Fossen, <i>Guidance and Control of Ocean Vehicles</i>
(Wiley 1994, \"Fossen\"), for export as an FMI 2.0 co-simulation FMU
(<code>Export.KaxanROV</code> &rarr; <code>fmus/KaxanROV.fmu</code>).</p>
<h4>Equations</h4>
<pre>  M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau = B F     (thesis eq. 2.18, 2.17)
  eta_dot = J(eta) nu                                                              (eq. 2.9)
  nu_r = nu - nu_c,  nu_c = [J1(eta2)^T nu_c^E; 0]                                  (eq. 2.19)</pre>
<h4>Structure</h4>
<ul>
<li><code>Functions</code>: S (eq. 2.12), J1 (2.4), J2 (2.8), J (2.9), M_RB (2.11), Kirchhoff
Coriolis matrix, g(&eta;) (2.16), current (2.19), allocation B (2.17), saturation, wrapAngle,
Tecnadyne 520/540 curves (§3.5).</li>
<li><code>Mechanics</code>: <code>Kinematics</code> (&eta;&#775; = J&nu;), <code>RigidBody</code>
(M = M<sub>RB</sub> + M<sub>A</sub>, C<sub>RB</sub>).</li>
<li><code>Hydrodynamics</code>: <code>AddedMassCoriolis</code>, <code>Damping</code>,
<code>Restoring</code>; <code>Environment.SeaCurrent</code>.</li>
<li><code>Thrusters</code>: <code>Tecnadyne520</code>, <code>Tecnadyne540</code>,
<code>Allocation</code>; <code>Control</code>: <code>PID</code>, <code>DepthHold</code>,
<code>HeadingHold</code>.</li>
<li><code>Data.Kaxan</code>: the vehicle's numbers, each once, with its source in the description;
<code>Vehicles.Kaxan</code> takes such a record and hands its fields to the components, and the
defaults of <code>Export.KaxanROV</code> read <code>Data.kaxan</code> (so one edit changes the FMU).</li>
<li><code>Vehicles.Kaxan</code> connects them (causal blocks with
<code>Interfaces.RealInput/RealOutput</code>); <code>Examples</code> run it;
<code>Export.KaxanROV</code> is the FMU top level.</li>
</ul>
<p>The model parameters that the thesis does not publish are estimated in
<a href=\"modelica://KaxanROV.UsersGuide.ParameterEstimation\">ParameterEstimation</a>; the heave
coefficients are calibrated to thesis table 4.4 in
<a href=\"modelica://KaxanROV.UsersGuide.Calibration\">Calibration</a>; where this library
deliberately differs from the thesis is listed in
<a href=\"modelica://KaxanROV.UsersGuide.ThesisCorrections\">ThesisCorrections</a>; the rumoca
constraints that shaped the code in <a href=\"modelica://KaxanROV.UsersGuide.RumocaNotes\">RumocaNotes</a>.</p>
</html>"));
end UsersGuide;
