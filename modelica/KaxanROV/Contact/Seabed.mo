within KaxanROV.Contact;
block Seabed "Seabed contact: an inclined plane against the corners of the vehicle's bounding box"
  parameter Types.Length length "Length of the bounding box (body x)";
  parameter Types.Length beam "Beam of the bounding box (body y)";
  parameter Types.Length height "Height of the bounding box (body z)";
  parameter Types.Position depth "Depth of the seabed below the NED origin (z, positive down)";
  parameter Types.Angle slope "Inclination of the seabed (0 = level)";
  parameter Types.Angle slopeDirection "Heading of the downhill direction of the seabed";
  parameter Types.TranslationalSpringConstant stiffness "Normal stiffness per corner";
  parameter Types.TranslationalDampingConstant damping "Normal damping per corner";
  parameter Types.Length rampDepth "Penetration over which the damping engages";
  parameter Real friction(min = 0) "Coulomb friction coefficient between frame and seabed";
  parameter Types.Velocity slipVelocity "Sliding speed at which friction reaches its Coulomb value";
  final parameter Types.Position corners[8,3] = {{-length/2, -beam/2, -height/2}, {-length/2, -beam/2, height/2}, {-length/2, beam/2, -height/2}, {-length/2, beam/2, height/2}, {length/2, -beam/2, -height/2}, {length/2, -beam/2, height/2}, {length/2, beam/2, -height/2}, {length/2, beam/2, height/2}} "Corners of the box in the body frame";
  final parameter Real n[3] = {-sin(slope)*cos(slopeDirection), -sin(slope)*sin(slopeDirection), cos(slope)} "Unit normal of the seabed plane into the ground (NED)";
  final parameter Types.Length reach = sqrt(length^2 + beam^2 + height^2)/2 "Distance of the corners from the body origin";
  Interfaces.RealInput eta[6] "Position and attitude of the vehicle";
  Interfaces.RealInput nu[6] "Body velocity of the vehicle";
  Interfaces.RealInput R[3,3] "Body -> NED rotation J1(eta2) of the vehicle";
  Interfaces.RealOutput tau[6] "Contact loads on the vehicle {X, Y, Z, K, M, N}";
  Interfaces.RealOutput altitude "Height of the lowest corner above the seabed, m";
  Interfaces.RealOutput force "Sum of the normal contact forces, N";
  Interfaces.RealOutput inContact "1 while the seabed pushes on the vehicle, else 0";
equation
  (tau, force) = Functions.seabedContact(eta, nu, R, corners, reach, depth, n, stiffness, damping, rampDepth, friction, slipVelocity);
  altitude = Functions.seabedAltitude(eta, R, corners, depth, n);
  inContact = noEvent(if force > 0 then 1.0 else 0.0);
  annotation(Documentation(info="<html>
<p>The seabed is the plane z = depth + tan(slope)&middot;(x cos(slopeDirection) + y sin(slopeDirection))
(NED). <code>Functions.seabedContact</code> gives the loads of its eight box corners,
<code>Functions.seabedAltitude</code> the height of the lowest corner above it. With the
KAXAN's stiffness (5&times;10<sup>4</sup> N/m per corner) the full vertical thrust (94 N) presses the
four lower corners about 0.5 mm into the ground; the damping (3000 N&middot;s/m per corner, about
critical for the four of them) lets a 0.2 m/s landing settle without bouncing away.</p>
</html>"));
end Seabed;
