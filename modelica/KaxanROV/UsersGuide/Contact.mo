within KaxanROV.UsersGuide;
class Contact "Seabed and platform contact: the model, its numbers, what it guarantees"
  annotation(Documentation(info="<html>
<p>The thesis lists collisions as future work (§6.3: the ROV passes through the buildings and
structures). <code>KaxanROV.Contact</code> adds them as penalty forces, without events.</p>
<h4>Model</h4>
<p>Contact points: the eight corners of the bounding box (1.1 &times; 0.65 &times; 0.5 m, thesis
§2.5, centred on the CG) against the seabed; the outline of the box in its mid plane against each
vertical platform leg. For a penetration &delta; (m) along the contact normal and its rate
&delta;&#775;, the normal force is f<sub>n</sub> = max(0, k&delta; + c&middot;min(1, &delta;/&delta;<sub>r</sub>)&middot;&delta;&#775;)
and friction is -&mu;f<sub>n</sub>v<sub>t</sub>/&radic;(|v<sub>t</sub>|<sup>2</sup> + v<sub>s</sub><sup>2</sup>).
The damping ramps in over &delta;<sub>r</sub> = 0.2 mm so f<sub>n</sub> is continuous at first
touch; max(0, &middot;) releases a separating point instead of pulling it back. Both keep the
right-hand side continuous, so rumoca's event-free FMU integrates an impact with its
error-controlled Dormand-Prince substeps inside one communication step: an impact cannot be
skipped (tunnelling) however large the communication step.</p>
<h4>Numbers (Data.TrainingSite)</h4>
<ul>
<li>k = 5&times;10<sup>4</sup> N/m per point: the full vertical thrust (94-101 N) presses the four
lower corners 0.5 mm into the seabed; a 1 m/s dive at full thrust penetrates about 8 mm.</li>
<li>Seabed c = 6000 N&middot;s/m per corner: damping ratio &zeta; &asymp; 2 for the vehicle
(m + added mass 188 kg) on four corners. A linear spring-damper contact that separates when its
force vanishes has the restitution e(&zeta; = 1) = e<sup>-2</sup> = 0.135 and e(2) = 0.048; sand
is far from elastic, so &zeta; = 2: a 0.2 m/s landing rebounds at under 0.01 m/s.</li>
<li>Leg c = 12000 N&middot;s/m: &zeta; &asymp; 2 against one leg (181 kg in surge).</li>
<li>&mu; = 0.5 on sand, 0.3 on steel legs; v<sub>s</sub> = 0.02 m/s. The regularisation makes
friction viscous below v<sub>s</sub>, so a vehicle resting on the seabed under a sideways load
(e.g. the heading PID's lateral thruster) creeps by millimetres per minute instead of sticking.</li>
</ul>
<h4>Tests (tests/test_contact_faults.py)</h4>
<p>Landing at 0.2 m/s: penetration 1.5 mm, rebound 0.008 m/s, no energy gain. Resting under
full thrust for 300 s at 16 ms steps: 0.56 mm penetration, heave/roll/pitch rates below
10<sup>-5</sup>, drift 0.4 mm. A leg hit at 0.5 m/s: 6 mm penetration, rebound below 0.05 m/s,
never through. The FMU matches the numpy reference (runner/thesis/reference_model.py, written
from fmus/KaxanROV.md) on a frictionless slope to 10<sup>-3</sup>.</p>
<h4>Limits</h4>
<p>The box is a box: the thrusters, skids and camera are inside it. The leg contact takes the
box's section in its mid plane, which is accurate for moderate roll and pitch. The braces of the
platform (horizontal members) are not contact bodies.</p>
</html>"));
end Contact;
