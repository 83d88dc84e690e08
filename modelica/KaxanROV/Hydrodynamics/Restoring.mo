within KaxanROV.Hydrodynamics;
block Restoring "Restoring load -g(eta) of weight and buoyancy (thesis eq. 2.16)"
  parameter Types.Mass m "Mass of the vehicle";
  parameter Types.Acceleration_g g "Gravitational acceleration";
  parameter Types.Density rho "Density of the water";
  parameter Types.Volume volume "Displaced volume (m/rho: neutrally buoyant)";
  parameter Types.Position rG[3] "Centre of gravity {xG, yG, zG} in the body frame";
  parameter Types.Position rB[3] "Centre of buoyancy {xB, yB, zB} in the body frame (z_B < 0: above)";
  final parameter Types.Force W = m*g "Weight W = m*g";
  final parameter Types.Force B = rho*g*volume "Buoyancy B = rho*g*volume";
  Interfaces.RealInput eta[6] "Position and attitude {x, y, z, phi, theta, psi}";
  Interfaces.RealInput R[3,3] "Body -> NED rotation J1(eta2), eq. 2.4";
  Interfaces.RealOutput tau[6] "Load -g(eta) on the vehicle";
equation
  tau = -Functions.restoringForces(R, W, B, rG, rB);
  annotation(Documentation(info="<html>
<p>General eq. 2.16 (see <code>Functions.restoringForces</code>), W = m g, B = &rho; g &nabla;.
With the KAXAN's data (<code>Data.Kaxan</code>) the vehicle is neutrally buoyant (&nabla; = m/&rho;) and the centre of buoyancy
is 10 cm above the centre of gravity, which gives roll and pitch a restoring moment
W&middot;BG&middot;sin(angle) &asymp; 106 N&middot;m&middot;sin(angle). The surface is not modelled:
buoyancy stays B also for z &lt; 0.</p>
</html>"));
end Restoring;
