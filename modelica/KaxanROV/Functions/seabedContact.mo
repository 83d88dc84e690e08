within KaxanROV.Functions;
function seabedContact "Penalty contact of box corners with an inclined seabed plane: body loads and normal force"
  input Real eta[6] "Position and attitude {x, y, z, phi, theta, psi} (NED)";
  input Real nu[6] "Body velocity {u, v, w, p, q, r}";
  input Real R[3,3] "Body -> NED rotation J1(eta2), eq. 2.4 (evaluated once by Mechanics.Kinematics)";
  input Real corners[:, 3] "Contact points in the body frame, m";
  input Real reach "Radius of a sphere about the body origin that contains every contact point, m";
  input Real depth "Seabed depth below the NED origin, m";
  input Real n[3] "Unit normal of the seabed plane, pointing into the ground (NED)";
  input Real stiffness "Normal stiffness per contact point, N/m";
  input Real damping "Normal damping per contact point, N.s/m";
  input Real rampDepth "Penetration over which the damping engages, m (keeps the force continuous)";
  input Real friction "Coulomb friction coefficient";
  input Real slipVelocity "Tangential speed at which friction reaches its Coulomb value, m/s";
  output Real tau[6] "Contact loads on the vehicle in the body frame {X, Y, Z, K, M, N}";
  output Real force "Sum of the normal contact forces, N";
protected
  Real r[3] "Contact point in the body frame";
  Real p[3] "Contact point in NED";
  Real v[3] "Velocity of the contact point in NED";
  Real vt[3] "Tangential velocity of the contact point in NED";
  Real penetration "Depth of the point below the plane, along n";
  Real rate "Penetration rate";
  Real fn "Normal force of the point";
  Real f[3] "Contact force of the point in NED";
  Real fb[3] "Contact force of the point in the body frame";
algorithm
  tau := zeros(6);
  force := 0;
  // no point of the sphere of radius reach about the body origin reaches the plane: no contact
  if noEvent((eta[1]*n[1] + eta[2]*n[2] + eta[3]*n[3]) - depth*n[3] + reach > 0) then
  for i in 1:size(corners, 1) loop
    r := {corners[i, 1], corners[i, 2], corners[i, 3]};
    p := {eta[1], eta[2], eta[3]} + R*r;
    penetration := (p[1]*n[1] + p[2]*n[2] + p[3]*n[3]) - depth*n[3];
    // a point above the plane carries no force: its velocity and friction are not needed
    if noEvent(penetration > 0) then
      v := R*({nu[1], nu[2], nu[3]} + cross({nu[4], nu[5], nu[6]}, r));
      rate := v*n;
      fn := noEvent(max(0.0, stiffness*penetration + damping*min(1.0, penetration/rampDepth)*rate));
      vt := v - (v*n)*n;
      f := -fn*n - friction*fn/sqrt(vt*vt + slipVelocity^2)*vt;
      fb := transpose(R)*f;
      tau := tau + cat(1, fb, cross(r, fb));
      force := force + fn;
    end if;
  end for;
  end if;
  annotation(Documentation(info="<html>
<p>Each contact point r<sub>i</sub> (the corners of the vehicle's bounding box) at
p<sub>i</sub> = &eta;<sub>1</sub> + J<sub>1</sub>(&eta;<sub>2</sub>) r<sub>i</sub> moves with
v<sub>i</sub> = J<sub>1</sub>(&nu;<sub>1</sub> + &nu;<sub>2</sub> &times; r<sub>i</sub>). Below the
plane (penetration &delta;<sub>i</sub> = (p<sub>i</sub> - p<sub>0</sub>)&middot;n &gt; 0, n the unit
normal into the ground) it gets the normal force
f<sub>n</sub> = max(0, k&delta; + c&middot;min(1, &delta;/&delta;<sub>r</sub>)&middot;&delta;&#775;) along -n and
a regularised Coulomb friction -&mu;f<sub>n</sub>v<sub>t</sub>/&radic;(|v<sub>t</sub>|<sup>2</sup> + v<sub>s</sub><sup>2</sup>)
opposite the tangential velocity. The damping ramps in over the first &delta;<sub>r</sub> of
penetration so the force is continuous at touch-down (no event is needed), and max(0, &middot;)
lets a point leave the ground without being pulled back (no sticking). The loads are summed in
the body frame, moments about the body origin. A point above the plane adds nothing, so its
velocity and friction are only evaluated while it penetrates, and no corner is looked at while
the sphere of radius <code>reach</code> about the body origin, which contains them all, is above the
plane (the usual, contact-free evaluation costs one plane distance). The distance of the box
above the plane is <code>seabedAltitude</code>. The rotation R = J<sub>1</sub>(&eta;<sub>2</sub>) is an input: the vehicle
evaluates it once per model evaluation (<code>Mechanics.Kinematics</code>).</p>
</html>"));
end seabedContact;
