within KaxanROV.Thrusters;
block Allocation "Thrust allocation tau = B*F from thruster positions and directions (thesis eq. 2.17)"
  parameter Types.Position r[4,3] "Thruster positions r_i in the body frame (row i = thruster i)";
  parameter Real d[4,3] = {{1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}} "Thrust directions d_i (unit vectors, row i = thruster i)";
  final parameter Real B[6,4] = Functions.allocationMatrix(r, d) "Allocation matrix, column i = [d_i; r_i x d_i]";
  Interfaces.RealInput F[4] "Thrusts F1..F4, N";
  Interfaces.RealOutput tau[6] "Forces and moments {X, Y, Z, K, M, N} on the vehicle";
equation
  tau = B*F;
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.17, &tau; = B F, with B built from the thruster geometry
(<code>Functions.allocationMatrix</code>). The KAXAN's positions (<code>Data.Kaxan</code>) reproduce the thesis'
<code>matrix_f_2_tau</code> exactly; the coordinates that do not enter B (r<sub>x</sub> of thrusters
1 and 2, r<sub>y</sub> of 3, r<sub>z</sub> of 4) were chosen from the 1.1 m &times; 0.65 m &times;
0.5 m frame.</p>
</html>"));
end Allocation;
