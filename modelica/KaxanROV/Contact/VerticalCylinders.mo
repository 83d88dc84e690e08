within KaxanROV.Contact;
block VerticalCylinders "Structure contact: vertical cylinders (platform legs) against the outline of the vehicle's bounding box"
  parameter Integer n(min = 0) "Number of cylinders";
  parameter Types.Length length "Length of the bounding box (body x)";
  parameter Types.Length beam "Beam of the bounding box (body y)";
  parameter Types.Position x[n] "North positions of the cylinder axes";
  parameter Types.Position y[n] "East positions of the cylinder axes";
  parameter Types.Length radius[n] "Radii of the cylinders";
  parameter Real present(min = 0, max = 1) "1 if the cylinders are in the water, 0 if not";
  parameter Types.TranslationalSpringConstant stiffness "Normal stiffness";
  parameter Types.TranslationalDampingConstant damping "Normal damping";
  parameter Types.Length rampDepth "Penetration over which the damping engages";
  parameter Real friction(min = 0) "Coulomb friction coefficient between frame and structure";
  parameter Types.Velocity slipVelocity "Sliding speed at which friction reaches its Coulomb value";
  Interfaces.RealInput eta[6] "Position and attitude of the vehicle";
  Interfaces.RealInput nu[6] "Body velocity of the vehicle";
  Interfaces.RealInput R[3,3] "Body -> NED rotation J1(eta2) of the vehicle";
  Interfaces.RealOutput tau[6] "Contact loads on the vehicle {X, Y, Z, K, M, N}";
  Interfaces.RealOutput clearance "Distance between the box and the nearest cylinder surface, m (< 0: penetration)";
  Interfaces.RealOutput force "Sum of the normal contact forces, N";
  Interfaces.RealOutput inContact "1 while a cylinder pushes on the vehicle, else 0";
protected
  Real tauAll[6] "Loads if the cylinders are present";
  Real forceAll "Normal force if the cylinders are present";
  Real clearanceAll "Clearance if the cylinders are present";
equation
  (tauAll, forceAll) = Functions.cylinderContact(eta, nu, R, length/2, beam/2, x, y, radius, stiffness, damping, rampDepth, friction, slipVelocity);
  clearanceAll = Functions.cylinderClearance(eta, R, length/2, beam/2, x, y, radius);
  tau = present*tauAll;
  force = present*forceAll;
  clearance = present*clearanceAll + (1 - present)*1e6;
  inContact = noEvent(if force > 0 then 1.0 else 0.0);
  annotation(Documentation(info="<html>
<p>The oil platform of thesis Fig. 3.3 stands on vertical legs through the whole water column.
<code>Functions.cylinderContact</code> gives the loads, <code>Functions.cylinderClearance</code>
the clearance; <code>present</code> switches the structure
in and out without changing the equations (a tunable parameter, so the FMU can fly with or
without the platform). 1&times;10<sup>6</sup> m stands for \"no structure\" in
<code>clearance</code>.</p>
</html>"));
end VerticalCylinders;
