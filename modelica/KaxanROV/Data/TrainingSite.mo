within KaxanROV.Data;
record TrainingSite "Where the vehicle flies: the seabed, the oil platform's legs and how contact with them behaves"
  // Seabed (thesis §3.2.3)
  parameter Types.Position seabedDepth = 30 "Depth of the seabed below the NED origin (the viewer's default sea bottom)";
  parameter Types.Angle seabedSlope = 0 "Inclination of the seabed (0 = level)";
  parameter Types.Angle seabedSlopeDirection = 0 "Heading of the seabed's downhill direction";
  // Oil platform (thesis §3.6.1 "Buildings", Fig. 3.3; viewer/assets/make_models.py)
  parameter Boolean platform = false "= true, if the oil platform stands in the water (the thesis' default view has none)";
  parameter Types.Position platformX = 20 "North position of the platform's centre (the viewer's default)";
  parameter Types.Position platformY = 8 "East position of the platform's centre (the viewer's default)";
  parameter Types.Position legX[4] = {-6, 6, 6, -6} "North offsets of the legs from the centre (the viewer's platform model)";
  parameter Types.Position legY[4] = {-6, -6, 6, 6} "East offsets of the legs from the centre (the viewer's platform model)";
  parameter Types.Length legRadius[4] = {0.6, 0.6, 0.6, 0.6} "Radii of the legs (the viewer's platform model)";
  // Contact (UsersGuide.Contact)
  parameter Types.TranslationalSpringConstant contactStiffness = 5e4 "Normal stiffness per contact point (94 N of thrust press the seabed about 0.5 mm)";
  parameter Types.TranslationalDampingConstant seabedDamping = 6000 "Normal damping per corner on the seabed (damping ratio about 2 for the four lower corners: restitution 0.05, a landing on sand)";
  parameter Types.TranslationalDampingConstant structureDamping = 12000 "Normal damping of a leg contact (damping ratio about 2 against one leg: restitution 0.05)";
  parameter Types.Length contactRampDepth = 2e-4 "Penetration over which the contact damping engages (keeps the force continuous)";
  parameter Real seabedFriction = 0.5 "Coulomb friction coefficient frame/sand (dry sand on aluminium is 0.4-0.6)";
  parameter Real structureFriction = 0.3 "Coulomb friction coefficient frame/steel leg (wet, fouled steel)";
  parameter Types.Velocity slipVelocity = 0.02 "Sliding speed at which friction reaches its Coulomb value (regularisation)";
  annotation(Documentation(info="<html>
<p>The training site's geometry and contact properties, one home for their defaults
(as <code>Kaxan</code> is for the vehicle's). The platform's legs match the viewer's platform
model (four legs of 0.6 m radius at &plusmn;6 m around its centre). Contact values are chosen,
not measured; <code>UsersGuide.Contact</code> explains them.</p>
</html>"));
end TrainingSite;
