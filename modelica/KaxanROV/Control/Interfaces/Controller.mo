within KaxanROV.Control.Interfaces;
partial block Controller "Interface of a KAXAN controller: the vehicle's measurements and the operator's set-points in, thruster voltages out"
  // the vehicle FMU's outputs of the same names (fmus/KaxanROV.md), at the communication point
  input Types.Position z(start = 0) "Depth, positive down (the depth sensor: with its bias)";
  input Types.Angle psi(start = 0) "Heading, not wrapped (the compass: with its bias)";
  input Types.Angle phi(start = 0) "Roll angle";
  input Types.Angle theta(start = 0) "Pitch angle";
  input Types.Velocity u(start = 0) "Surge velocity";
  input Types.Velocity v(start = 0) "Sway velocity";
  input Types.Velocity w(start = 0) "Heave velocity";
  input Types.AngularVelocity r(start = 0) "Yaw rate";
  // the operator's set-points and pad
  input Types.Position depth_ref(start = 0) "Desired depth Z_d (the triggers move it)";
  input Types.Angle heading_ref(start = 0) "Desired heading psi_d (the lateral stick turns it while heading hold is on)";
  input Boolean depth_hold(start = false) "= true, if the operator wants the depth held";
  input Boolean heading_hold(start = false) "= true, if the operator wants the heading held";
  input Types.Voltage V1_pad(start = 0) "The pad's voltage for thruster 1 (back left)";
  input Types.Voltage V2_pad(start = 0) "The pad's voltage for thruster 2 (back right)";
  input Types.Voltage V3_pad(start = 0) "The pad's voltage for thruster 3 (lateral)";
  input Types.Voltage V4_pad(start = 0) "The pad's voltage for thruster 4 (vertical)";
  // what the vehicle gets
  output Types.Voltage V1_cmd "Control voltage for thruster 1 (back left), -5..5 V";
  output Types.Voltage V2_cmd "Control voltage for thruster 2 (back right), -5..5 V";
  output Types.Voltage V3_cmd "Control voltage for thruster 3 (lateral), -5..5 V";
  output Types.Voltage V4_cmd "Control voltage for thruster 4 (vertical), -5..5 V";
  annotation(Documentation(info="<html>
<p>Extend this block and give the four outputs an equation each; a thruster the controller
leaves to the operator passes the pad through (<code>V1_cmd = V1_pad</code>). The names are the
interface: the runner connects a controller FMU by name (README.md, \"Controllers\"):</p>
<ul>
<li><b>inputs</b>: any output of the vehicle FMU by its name (here the pose, the velocities that
a depth or heading loop needs; add more in your own block: <code>u_dot</code>, <code>altitude</code> ...),
the operator's <code>depth_ref</code>, <code>heading_ref</code>, <code>depth_hold</code>,
<code>heading_hold</code> and the pad's voltages <code>V1_pad .. V4_pad</code> (a controller of
another tool that does not write <code>Vk_cmd</code> may read the pad's voltage as
<code>Vk_cmd</code> instead);</li>
<li><b>outputs</b>: any of <code>V1_cmd .. V4_cmd</code>, the vehicle's thruster inputs; what a
controller does not write stays the pad's.</li>
</ul>
<p>The runner reads the inputs at every communication point and holds the outputs over the
step (zero-order hold): a controller FMU sees the vehicle one step later than the vehicle's
built-in holds do (<code>fmus/KaxanAutopilot.md</code> measures what that costs). <code>z</code> and
<code>psi</code> are the sensors: an instructor's sensor bias is in them.</p>
</html>"));
end Controller;
