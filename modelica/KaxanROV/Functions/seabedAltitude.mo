within KaxanROV.Functions;
function seabedAltitude "Height of the lowest of a set of body points above an inclined seabed plane"
  input Real eta[6] "Position and attitude {x, y, z, phi, theta, psi} (NED)";
  input Real R[3,3] "Body -> NED rotation J1(eta2), eq. 2.4";
  input Real corners[:, 3] "Points in the body frame, m";
  input Real depth "Seabed depth below the NED origin, m";
  input Real n[3] "Unit normal of the seabed plane, pointing into the ground (NED)";
  output Real altitude "Smallest vertical distance of a point above the seabed, m (< 0: below)";
protected
  Real p[3] "Point in NED";
  Real penetration "Depth of the point below the plane, along n";
algorithm
  altitude := 1e6;
  for i in 1:size(corners, 1) loop
    p := {eta[1], eta[2], eta[3]} + R*{corners[i, 1], corners[i, 2], corners[i, 3]};
    penetration := (p[1]*n[1] + p[2]*n[2] + p[3]*n[3]) - depth*n[3];
    altitude := noEvent(min(altitude, -penetration/n[3]));
  end for;
  annotation(Documentation(info="<html>
<p>Each point p<sub>i</sub> = &eta;<sub>1</sub> + J<sub>1</sub>(&eta;<sub>2</sub>) r<sub>i</sub> is
&delta;<sub>i</sub> = (p<sub>i</sub> - p<sub>0</sub>)&middot;n below the plane through
p<sub>0</sub> = (0, 0, depth) with the unit normal n into the ground; its vertical height above
the plane is -&delta;<sub>i</sub>/n<sub>z</sub>. The altitude is the smallest of them (negative
once a point is below the plane). The same geometry as <code>seabedContact</code>; a separate
function because the altitude is an output only, which the model's derivatives do not need.</p>
</html>"));
end seabedAltitude;
