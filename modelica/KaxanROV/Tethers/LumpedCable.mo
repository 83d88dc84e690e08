within KaxanROV.Tethers;
model LumpedCable "Lumped-mass elastic cable from a top point to a bottom point, in water with a current"
  parameter Integer n(min = 2) = 10 "Number of segments (n - 1 free nodes)";
  parameter Types.Length diameter "Outer diameter";
  parameter Real massPerLength(unit = "kg/m") "Mass per metre in air";
  parameter Types.Force axialStiffness "Axial stiffness EA";
  parameter Real axialDamping(unit = "N.s") "Axial damping: tension per unit strain rate";
  parameter Real normalDrag "Drag coefficient across the cable, C_n";
  parameter Real tangentialDrag "Skin-friction coefficient along the cable, C_t";
  parameter Types.Density rho "Density of the water";
  parameter Types.Acceleration_g g "Gravitational acceleration";
  parameter Types.Position topStart[3] "Top end at t = 0 (NED), for the initial nodes";
  parameter Types.Position bottomStart[3] "Bottom end at t = 0 (NED), for the initial nodes";
  final parameter Real displaced(unit = "kg/m") = rho*3.141592653589793*diameter^2/4 "Displaced water per metre";
  final parameter Real weightInWater(unit = "N/m") = (massPerLength - displaced)*g "Weight minus buoyancy per metre";
  constant Types.Velocity vEps = 1e-3 "Regularises |v| in the quadratic drag";
  constant Types.Length lEps = 1e-4 "Regularises a segment's length when its two ends meet";
  Interfaces.RealInput top[3] "Top end (surface point), NED, m";
  Interfaces.RealInput topVelocity[3] "Velocity of the top end, NED, m/s";
  Interfaces.RealInput bottom[3] "Bottom end (the vehicle's attachment point), NED, m";
  Interfaces.RealInput bottomVelocity[3] "Velocity of the bottom end, NED, m/s";
  Interfaces.RealInput paidOut "Unstretched cable length between the ends, m";
  Interfaces.RealInput current[3] "Water velocity, NED, m/s";
  Interfaces.RealOutput bottomForce[3] "Force of the cable on the bottom end (the vehicle), NED, N";
  Interfaces.RealOutput tensionTop "Tension of the top segment, N";
  Interfaces.RealOutput tensionBottom "Tension of the bottom segment, N";
  Types.Position px[n - 1](start = {topStart[1] + (bottomStart[1] - topStart[1])*i/n for i in 1:n - 1}, each fixed = true) "Node north positions";
  Types.Position py[n - 1](start = {topStart[2] + (bottomStart[2] - topStart[2])*i/n for i in 1:n - 1}, each fixed = true) "Node east positions";
  Types.Position pz[n - 1](start = {topStart[3] + (bottomStart[3] - topStart[3])*i/n for i in 1:n - 1}, each fixed = true) "Node depths";
  Types.Velocity vx[n - 1](each start = 0, each fixed = true) "Node north velocities";
  Types.Velocity vy[n - 1](each start = 0, each fixed = true) "Node east velocities";
  Types.Velocity vz[n - 1](each start = 0, each fixed = true) "Node down velocities";
  Types.Length segmentLength "Unstretched segment length paidOut/n";
  Types.Mass nodeMass "Mass of a node: one segment's cable plus its added mass";
protected
  Real dx[n] "Segment vectors (node j-1 -> node j), north";
  Real dy[n] "Segment vectors, east";
  Real dz[n] "Segment vectors, down";
  Real wx[n] "Segment relative velocities, north";
  Real wy[n] "Segment relative velocities, east";
  Real wz[n] "Segment relative velocities, down";
  Types.Length len[n] "Stretched segment lengths";
  Types.Force T[n] "Segment tensions (a cable cannot push)";
  Real tx[n - 1] "Node tangents, north";
  Real ty[n - 1] "Node tangents, east";
  Real tz[n - 1] "Node tangents, down";
  Real ux[n - 1] "Node velocities relative to the water, north";
  Real uy[n - 1] "Node velocities relative to the water, east";
  Real uz[n - 1] "Node velocities relative to the water, down";
  Real ut[n - 1] "Tangential relative speeds";
  Real un[n - 1] "Normal relative speeds (regularised)";
  Real ubx "Bottom end velocity relative to the water, north";
  Real uby "Bottom end velocity relative to the water, east";
  Real ubz "Bottom end velocity relative to the water, down";
  Real ubt "Bottom end tangential relative speed";
  Real ubn "Bottom end normal relative speed (regularised)";
  Real halfDrag = 0.25*rho*diameter*segmentLength "Drag factor rho/2 d L0/2 of the half segment at the bottom end";
  Real drag = 0.5*rho*diameter*segmentLength "Drag factor rho/2 d L0 of a node";
equation
  segmentLength = noEvent(max(paidOut, 0.1))/n;
  nodeMass = (massPerLength + displaced)*segmentLength;
  // segments: from the top end through the nodes to the bottom end
  dx[1] = px[1] - top[1];
  dy[1] = py[1] - top[2];
  dz[1] = pz[1] - top[3];
  wx[1] = vx[1] - topVelocity[1];
  wy[1] = vy[1] - topVelocity[2];
  wz[1] = vz[1] - topVelocity[3];
  for j in 2:n - 1 loop
    dx[j] = px[j] - px[j - 1];
    dy[j] = py[j] - py[j - 1];
    dz[j] = pz[j] - pz[j - 1];
    wx[j] = vx[j] - vx[j - 1];
    wy[j] = vy[j] - vy[j - 1];
    wz[j] = vz[j] - vz[j - 1];
  end for;
  dx[n] = bottom[1] - px[n - 1];
  dy[n] = bottom[2] - py[n - 1];
  dz[n] = bottom[3] - pz[n - 1];
  wx[n] = bottomVelocity[1] - vx[n - 1];
  wy[n] = bottomVelocity[2] - vy[n - 1];
  wz[n] = bottomVelocity[3] - vz[n - 1];
  for j in 1:n loop
    len[j] = sqrt(dx[j]^2 + dy[j]^2 + dz[j]^2 + lEps^2);
    T[j] = noEvent(max(0.0, axialStiffness*(len[j] - segmentLength)/segmentLength + axialDamping*(dx[j]*wx[j] + dy[j]*wy[j] + dz[j]*wz[j])/(len[j]*segmentLength)));
  end for;
  // nodes: tensions of the two segments, drag, weight in water
  for i in 1:n - 1 loop
    tx[i] = (dx[i] + dx[i + 1])/sqrt((dx[i] + dx[i + 1])^2 + (dy[i] + dy[i + 1])^2 + (dz[i] + dz[i + 1])^2 + lEps^2);
    ty[i] = (dy[i] + dy[i + 1])/sqrt((dx[i] + dx[i + 1])^2 + (dy[i] + dy[i + 1])^2 + (dz[i] + dz[i + 1])^2 + lEps^2);
    tz[i] = (dz[i] + dz[i + 1])/sqrt((dx[i] + dx[i + 1])^2 + (dy[i] + dy[i + 1])^2 + (dz[i] + dz[i + 1])^2 + lEps^2);
    ux[i] = vx[i] - current[1];
    uy[i] = vy[i] - current[2];
    uz[i] = vz[i] - current[3];
    ut[i] = ux[i]*tx[i] + uy[i]*ty[i] + uz[i]*tz[i];
    un[i] = sqrt((ux[i] - ut[i]*tx[i])^2 + (uy[i] - ut[i]*ty[i])^2 + (uz[i] - ut[i]*tz[i])^2 + vEps^2);
    nodeMass*der(vx[i]) = T[i + 1]*dx[i + 1]/len[i + 1] - T[i]*dx[i]/len[i] - drag*(normalDrag*un[i]*(ux[i] - ut[i]*tx[i]) + 3.141592653589793*tangentialDrag*sqrt(ut[i]^2 + vEps^2)*ut[i]*tx[i]);
    nodeMass*der(vy[i]) = T[i + 1]*dy[i + 1]/len[i + 1] - T[i]*dy[i]/len[i] - drag*(normalDrag*un[i]*(uy[i] - ut[i]*ty[i]) + 3.141592653589793*tangentialDrag*sqrt(ut[i]^2 + vEps^2)*ut[i]*ty[i]);
    nodeMass*der(vz[i]) = T[i + 1]*dz[i + 1]/len[i + 1] - T[i]*dz[i]/len[i] - drag*(normalDrag*un[i]*(uz[i] - ut[i]*tz[i]) + 3.141592653589793*tangentialDrag*sqrt(ut[i]^2 + vEps^2)*ut[i]*tz[i]) + weightInWater*segmentLength;
  end for;
  der(px) = vx;
  der(py) = vy;
  der(pz) = vz;
  // the bottom end: the last segment's tension, half a segment's weight and drag
  ubx = bottomVelocity[1] - current[1];
  uby = bottomVelocity[2] - current[2];
  ubz = bottomVelocity[3] - current[3];
  ubt = (ubx*dx[n] + uby*dy[n] + ubz*dz[n])/len[n];
  ubn = sqrt((ubx - ubt*dx[n]/len[n])^2 + (uby - ubt*dy[n]/len[n])^2 + (ubz - ubt*dz[n]/len[n])^2 + vEps^2);
  bottomForce[1] = -T[n]*dx[n]/len[n] - halfDrag*(normalDrag*ubn*(ubx - ubt*dx[n]/len[n]) + 3.141592653589793*tangentialDrag*sqrt(ubt^2 + vEps^2)*ubt*dx[n]/len[n]);
  bottomForce[2] = -T[n]*dy[n]/len[n] - halfDrag*(normalDrag*ubn*(uby - ubt*dy[n]/len[n]) + 3.141592653589793*tangentialDrag*sqrt(ubt^2 + vEps^2)*ubt*dy[n]/len[n]);
  bottomForce[3] = -T[n]*dz[n]/len[n] - halfDrag*(normalDrag*ubn*(ubz - ubt*dz[n]/len[n]) + 3.141592653589793*tangentialDrag*sqrt(ubt^2 + vEps^2)*ubt*dz[n]/len[n]) + weightInWater*segmentLength/2;
  tensionTop = T[1];
  tensionBottom = T[n];
  annotation(Documentation(info="<html>
<p>Nodes i = 1..n-1 between n segments of unstretched length L<sub>0</sub> = paidOut/n; the top
and bottom ends are inputs (positions and velocities). Segment j (node j-1 &rarr; node j, d<sub>j</sub>,
length l<sub>j</sub>) carries the tension T<sub>j</sub> = max(0, EA (l<sub>j</sub> - L<sub>0</sub>)/L<sub>0</sub> +
c<sub>a</sub> l&#775;<sub>j</sub>/L<sub>0</sub>): elastic, with axial damping, and never compressive. Node i
has the mass (&mu; + &rho;&pi;d<sup>2</sup>/4) L<sub>0</sub> (cable plus added mass, taken
isotropic) and</p>
<pre>  m a_i = T_(i+1) e_(i+1) - T_i e_i - rho/2 d L0 (C_n |u_n| u_n + pi C_t |u_t| u_t) + w L0 e_z</pre>
<p>with e<sub>j</sub> = d<sub>j</sub>/l<sub>j</sub>, u the node's velocity relative to the water split
along the local tangent (the mean of the two segments) and across it, and w the weight in water
per metre. The vehicle gets -T<sub>n</sub> e<sub>n</sub> plus the weight and drag of the half
segment at its end. At rest and with no current the node positions approach the elastic catenary
(tests/test_tether.py compares them with the analytic one).</p>
<p>Stiffness: a segment of L<sub>0</sub> = 5 m with EA = 10<sup>5</sup> N is a 2&times;10<sup>4</sup> N/m
spring on a 3 kg node (about 80 rad/s). The axial damping is stiffer: it grows as 1/L<sub>0</sub>
while the critical damping of a segment does not, so on a short cable the highest axial modes are
overdamped (15 m in 10 segments: eigenvalues down to -6000 1/s, every oscillation slower than
100 rad/s). An explicit Dormand-Prince step would need 0.5 ms substeps for stability alone;
<code>Export.Tether</code> is built with kaxan build's Runge-Kutta-Chebyshev integrator, stable
far out on the negative real axis. A taut cable pulls the vehicle back when it flies further
than the paid-out length.</p>
</html>"));
end LumpedCable;
