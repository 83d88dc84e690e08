within KaxanROV.Export;
model Tether "Umbilical for FMI export: surface point and vehicle attachment point in; force on the vehicle, tensions, node positions out"
  constant Integer n = 10 "Number of segments";
  parameter Types.Length diameter(min = 1e-3, max = 0.5) = Data.umbilical.diameter "Outer diameter";
  parameter Real mass_per_length(unit = "kg/m", min = 1e-3, max = 100) = Data.umbilical.massPerLength "Mass per metre in air";
  parameter Types.Force EA(min = 1e2, max = 1e9) = Data.umbilical.axialStiffness "Axial stiffness";
  parameter Real axial_damping(unit = "N.s", min = 0, max = 1e7) = Data.umbilical.axialDamping "Axial damping per unit strain rate";
  parameter Real Cn(min = 0, max = 5) = Data.umbilical.normalDrag "Cross-flow drag coefficient";
  parameter Real Ct(min = 0, max = 1) = Data.umbilical.tangentialDrag "Skin-friction coefficient along the cable";
  parameter Types.Density rho(min = 900, max = 1100) = Data.kaxan.rho "Density of the water";
  parameter Types.Acceleration_g g(min = 9, max = 10) = Data.kaxan.g "Gravitational acceleration";
  parameter Boolean attached = true "= true, if the cable pulls on the vehicle (false: force_x/y/z = 0)";
  parameter Types.Time follow_time(min = 1e-3, max = 10) = 0.2 "Time constant with which the cable's end follows the vehicle's attachment point between communication points";
  parameter Types.Position top_x0(min = -1e4, max = 1e4) = -10 "Surface end at t = 0, NED north (initial straight cable)";
  parameter Types.Position top_y0(min = -1e4, max = 1e4) = 0 "Surface end at t = 0, NED east";
  parameter Types.Position top_z0(min = -1e4, max = 1e4) = 0 "Surface end at t = 0, NED depth";
  parameter Types.Position rov_x0(min = -1e4, max = 1e4) = -0.3 "Vehicle end at t = 0, NED north";
  parameter Types.Position rov_y0(min = -1e4, max = 1e4) = 0 "Vehicle end at t = 0, NED east";
  parameter Types.Position rov_z0(min = -1e4, max = 1e4) = 4.75 "Vehicle end at t = 0, NED depth";
  input Types.Position rov_x(start = -0.3) "Vehicle's attachment point, NED north";
  input Types.Position rov_y(start = 0) "Vehicle's attachment point, NED east";
  input Types.Position rov_z(start = 4.75) "Vehicle's attachment point, NED depth";
  input Types.Velocity rov_vx(start = 0) "Velocity of the attachment point, NED north";
  input Types.Velocity rov_vy(start = 0) "Velocity of the attachment point, NED east";
  input Types.Velocity rov_vz(start = 0) "Velocity of the attachment point, NED down";
  input Types.Position top_x(start = -10) "Surface end (a vessel's A-frame), NED north";
  input Types.Position top_y(start = 0) "Surface end, NED east";
  input Types.Position top_z(start = 0) "Surface end, NED depth";
  input Types.Velocity top_vx(start = 0) "Velocity of the surface end, NED north";
  input Types.Velocity top_vy(start = 0) "Velocity of the surface end, NED east";
  input Types.Velocity top_vz(start = 0) "Velocity of the surface end, NED down";
  input Types.Length paid_out(start = Data.umbilical.length) "Unstretched length paid out by the winch";
  input Types.Velocity current_speed(start = 0) "Sea-current speed V_c (as the vehicle's input)";
  input Types.Angle current_alpha(start = 0) "Sea-current angle of attack alpha_c";
  input Types.Angle current_beta(start = 0) "Sea-current sideslip angle beta_c";
  output Types.Force force_x "Force of the cable on the vehicle, NED north";
  output Types.Force force_y "Force of the cable on the vehicle, NED east";
  output Types.Force force_z "Force of the cable on the vehicle, NED down";
  output Types.Force tension_top "Tension at the surface end";
  output Types.Force tension_rov "Tension at the vehicle end";
  output Types.Length distance "Straight distance between the two ends";
  output Types.Position node_x[n - 1] "Node north positions, surface to vehicle";
  output Types.Position node_y[n - 1] "Node east positions, surface to vehicle";
  output Types.Position node_z[n - 1] "Node depths, surface to vehicle";
  Types.Position bottom[3](start = {rov_x0, rov_y0, rov_z0}, each fixed = true) "The cable's vehicle end: moves with the attachment point's velocity, corrected towards its position";
  Tethers.LumpedCable cable(n = n, diameter = diameter, massPerLength = mass_per_length, axialStiffness = EA, axialDamping = axial_damping, normalDrag = Cn, tangentialDrag = Ct, rho = rho, g = g, topStart = {top_x0, top_y0, top_z0}, bottomStart = {rov_x0, rov_y0, rov_z0}) "The lumped-mass cable";
equation
  cable.top = {top_x, top_y, top_z};
  cable.topVelocity = {top_vx, top_vy, top_vz};
  // A master holds rov_x.. constant over a communication step; moving the end with the
  // attachment point's velocity instead (a first-order hold) keeps a taut cable from being
  // jerked by the step-wise position, and the correction removes any drift.
  der(bottom) = {rov_vx, rov_vy, rov_vz} + ({rov_x, rov_y, rov_z} - bottom)/follow_time;
  cable.bottom = bottom;
  cable.bottomVelocity = {rov_vx, rov_vy, rov_vz};
  cable.paidOut = paid_out;
  cable.current = current_speed*{cos(current_alpha)*cos(current_beta), sin(current_beta), sin(current_alpha)*cos(current_beta)};
  {force_x, force_y, force_z} = (if attached then 1.0 else 0.0)*cable.bottomForce;
  tension_top = cable.tensionTop;
  tension_rov = cable.tensionBottom;
  distance = sqrt((bottom[1] - top_x)^2 + (bottom[2] - top_y)^2 + (bottom[3] - top_z)^2);
  node_x = cable.px;
  node_y = cable.py;
  node_z = cable.pz;
  annotation(experiment(StopTime = 60, Interval = 0.01, Tolerance = 1e-3),
    Documentation(info="<html>
<p>Signal-only top level of <code>Tethers.LumpedCable</code> (10 segments) with the FMI names of
fmus/Tether.md. Coupled to fmus/KaxanROV.fmu in systems/kaxan-tether.xml: KaxanROV's
<code>attach_x..attach_vz</code> drive <code>rov_x..rov_vz</code>, and
<code>force_x..force_z</code> drive KaxanROV's <code>attach_Fx..attach_Fz</code>. The current
inputs take the same values as the vehicle's (thesis eq. 2.19's NED current direction).</p>
<p>Tolerance: the FMU is stepped by the Runge-Kutta-Chebyshev method (kaxan build's
<code>integrator = \"rkc\"</code>, second order). At 10<sup>-3</sup> its error on the coupled
manoeuvre is a small fraction of what the co-simulation's 10 ms coupling itself changes
(<code>kaxan bench --only system_trajectory</code> measures both, fmus/Tether.md quotes them).</p>
</html>"));
end Tether;
