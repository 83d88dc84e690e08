within KaxanROV.Functions;
function cylinderClearance "Smallest distance between the outline of the vehicle's box and vertical cylinders (platform legs)"
  input Real eta[6] "Position and attitude {x, y, z, phi, theta, psi} (NED)";
  input Real R[3,3] "Body -> NED rotation J1(eta2), eq. 2.4";
  input Real halfLength "Half length of the box (body x), m";
  input Real halfBeam "Half beam of the box (body y), m";
  input Real axisX[:] "North positions of the cylinder axes, m";
  input Real axisY[size(axisX, 1)] "East positions of the cylinder axes, m";
  input Real radius[size(axisX, 1)] "Radii of the cylinders, m";
  output Real clearance "Smallest distance between the box and a cylinder surface, m (< 0: penetration)";
protected
  constant Real eps = 1e-6 "Regularises the distance when an axis touches the box outline, m";
  Real d[3] = {R[3,1], R[3,2], R[3,3]} "The vertical (NED z) in the body frame, row 3 of J1";
  Real a[3] "Axis point at the vehicle's depth, body frame";
  Real s[2] "From the nearest box point to the axis, body x-y";
  Real rho "Distance of the axis from the box outline";
algorithm
  clearance := 1e6;
  for j in 1:size(axisX, 1) loop
    a := transpose(R)*{axisX[j] - eta[1], axisY[j] - eta[2], 0.0};
    a := a - (a[3]/d[3])*d;
    s := {a[1] - noEvent(max(-halfLength, min(halfLength, a[1]))), a[2] - noEvent(max(-halfBeam, min(halfBeam, a[2])))};
    rho := sqrt(s*s + eps^2);
    clearance := noEvent(min(clearance, rho - radius[j]));
  end for;
  annotation(Documentation(info="<html>
<p>The geometry of <code>cylinderContact</code>: each axis is followed along the vertical to the
body's mid plane, the nearest point of the box outline (&plusmn;L/2 &times; &plusmn;B/2) is found by
clamping, and the clearance of the cylinder is that distance minus its radius (regularised by
10<sup>-6</sup> m). The smallest over the cylinders is returned. A separate function because the
clearance is an output only, which the model's derivatives do not need.</p>
</html>"));
end cylinderClearance;
