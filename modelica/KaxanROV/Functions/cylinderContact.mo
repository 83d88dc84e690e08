within KaxanROV.Functions;
function cylinderContact "Penalty contact of vertical cylinders (platform legs) with the vehicle's box: body loads and normal force"
  input Real eta[6] "Position and attitude {x, y, z, phi, theta, psi} (NED)";
  input Real nu[6] "Body velocity {u, v, w, p, q, r}";
  input Real R[3,3] "Body -> NED rotation J1(eta2), eq. 2.4 (evaluated once by Mechanics.Kinematics)";
  input Real halfLength "Half length of the box (body x), m";
  input Real halfBeam "Half beam of the box (body y), m";
  input Real axisX[:] "North positions of the cylinder axes, m";
  input Real axisY[size(axisX, 1)] "East positions of the cylinder axes, m";
  input Real radius[size(axisX, 1)] "Radii of the cylinders, m";
  input Real stiffness "Normal stiffness, N/m";
  input Real damping "Normal damping, N.s/m";
  input Real rampDepth "Penetration over which the damping engages, m";
  input Real friction "Coulomb friction coefficient";
  input Real slipVelocity "Tangential speed at which friction reaches its Coulomb value, m/s";
  output Real tau[6] "Contact loads on the vehicle in the body frame {X, Y, Z, K, M, N}";
  output Real force "Sum of the normal contact forces, N";
protected
  constant Real eps = 1e-6 "Regularises the distance when an axis touches the box outline, m";
  Real d[3] = {R[3,1], R[3,2], R[3,3]} "The vertical (NED z) in the body frame, row 3 of J1";
  Real a[3] "Axis point at the vehicle's depth, body frame";
  Real s[2] "From the nearest box point to the axis, body x-y";
  Real c[3] "Nearest point of the box outline, body frame";
  Real nb[3] "Contact normal (box -> axis), body frame";
  Real vb[3] "Velocity of the contact point, body frame";
  Real vt[3] "Tangential velocity of the contact point";
  Real rho "Distance of the axis from the box outline";
  Real penetration "Radius minus distance";
  Real fn "Normal force";
  Real fb[3] "Contact force on the vehicle, body frame";
algorithm
  tau := zeros(6);
  force := 0;
  for j in 1:size(axisX, 1) loop
    // the box outline lies within halfLength^2 + halfBeam^2 of the body origin and the axis point a
    // (on the vertical line) no nearer than the horizontal distance: a leg farther than that plus
    // its radius cannot touch
    if noEvent((axisX[j] - eta[1])^2 + (axisY[j] - eta[2])^2 < (sqrt(halfLength^2 + halfBeam^2) + radius[j])^2) then
    // the axis through (axisX, axisY, z) in the body frame, moved along the vertical to body z = 0
    a := transpose(R)*{axisX[j] - eta[1], axisY[j] - eta[2], 0.0};
    a := a - (a[3]/d[3])*d;
    c := {noEvent(max(-halfLength, min(halfLength, a[1]))), noEvent(max(-halfBeam, min(halfBeam, a[2]))), 0.0};
    s := {a[1] - c[1], a[2] - c[2]};
    rho := sqrt(s*s + eps^2);
    penetration := radius[j] - rho;
    // a cylinder that does not touch the box carries no force
    if noEvent(penetration > 0) then
      nb := {s[1]/rho, s[2]/rho, 0.0};
      vb := {nu[1], nu[2], nu[3]} + cross({nu[4], nu[5], nu[6]}, c);
      fn := noEvent(max(0.0, stiffness*penetration + damping*min(1.0, penetration/rampDepth)*(vb*nb)));
      vt := vb - (vb*nb)*nb;
      fb := -fn*nb - friction*fn/sqrt(vt*vt + slipVelocity^2)*vt;
      tau := tau + cat(1, fb, cross(c, fb));
      force := force + fn;
    end if;
    end if;
  end for;
  annotation(Documentation(info="<html>
<p>Each cylinder is a vertical line (x<sub>j</sub>, y<sub>j</sub>) of radius R<sub>j</sub> through the
whole water column. Its axis is expressed in the body frame and followed along the vertical to
the body's mid plane (body z = 0); the nearest point c of the box outline
(&plusmn;L/2 &times; &plusmn;B/2) to that axis point is the contact point. The penetration
&delta; = R<sub>j</sub> - |a - c| gives the normal force
f<sub>n</sub> = max(0, k&delta; + c&middot;min(1, &delta;/&delta;<sub>r</sub>)&middot;&delta;&#775;) (the same
law as <code>seabedContact</code>) along the normal from the box to the axis, plus regularised
Coulomb friction against the tangential velocity of c (vertical and horizontal sliding). A leg
whose axis is horizontally farther from the body origin than its radius plus the half diagonal
of the box outline cannot touch and is skipped; the force terms are only evaluated for a
cylinder that penetrates. The clearance is <code>cylinderClearance</code>; R = J<sub>1</sub>(&eta;<sub>2</sub>)
is an input, evaluated once by <code>Mechanics.Kinematics</code>.</p>
<p>Limits: roll and pitch are assumed moderate (the box's section through the cylinder is taken
in the body mid plane), and a penetration deeper than the cylinder radius would lose the normal
direction; with the default stiffness a 0.5 m/s impact penetrates about 4 cm.</p>
</html>"));
end cylinderContact;
