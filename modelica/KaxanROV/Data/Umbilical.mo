within KaxanROV.Data;
record Umbilical "A light ROV umbilical (the thesis gives none: typical values for a small work-class tether)"
  parameter Types.Length length = 50 "Paid-out length (the training site's 30 m depth plus scope)";
  parameter Types.Length diameter = 0.016 "Outer diameter (small-ROV tethers: 12-20 mm)";
  parameter Real massPerLength(unit = "kg/m") = 0.25 "Mass per metre in air (slightly heavier than the 0.206 kg/m it displaces)";
  parameter Types.Force axialStiffness = 1e5 "Axial stiffness EA of an aramid strength member (1e5-5e5 N)";
  parameter Real axialDamping(unit = "N.s") = 1500 "Axial damping per unit strain rate (about half critical for a 5 m segment)";
  parameter Real normalDrag = 1.2 "Cross-flow drag coefficient of a cylinder (Hoerner, Re ~ 1e4)";
  parameter Real tangentialDrag = 0.01 "Skin-friction coefficient along the cable (per unit wetted area)";
  annotation(Documentation(info="<html><p>Defaults of <code>Export.Tether</code>; see
<code>Tethers.LumpedCable</code> for the model.</p></html>"));
end Umbilical;
