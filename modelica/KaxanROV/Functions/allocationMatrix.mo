within KaxanROV.Functions;
function allocationMatrix "Thrust allocation matrix B from thruster positions and directions (thesis eq. 2.17)"
  input Real r[4,3] "Thruster positions r_i in the body frame (row i = thruster i), m";
  input Real d[4,3] "Thrust directions d_i, unit vectors (row i = thruster i)";
  output Real B[6,4] "B, column i = [d_i; r_i x d_i]";
protected
  Real c1[3] = cross({r[1,1], r[1,2], r[1,3]}, {d[1,1], d[1,2], d[1,3]}) "r_1 x d_1";
  Real c2[3] = cross({r[2,1], r[2,2], r[2,3]}, {d[2,1], d[2,2], d[2,3]}) "r_2 x d_2";
  Real c3[3] = cross({r[3,1], r[3,2], r[3,3]}, {d[3,1], d[3,2], d[3,3]}) "r_3 x d_3";
  Real c4[3] = cross({r[4,1], r[4,2], r[4,3]}, {d[4,1], d[4,2], d[4,3]}) "r_4 x d_4";
algorithm
  B := {{d[1,1], d[2,1], d[3,1], d[4,1]},
        {d[1,2], d[2,2], d[3,2], d[4,2]},
        {d[1,3], d[2,3], d[3,3], d[4,3]},
        {c1[1], c2[1], c3[1], c4[1]},
        {c1[2], c2[2], c3[2], c4[2]},
        {c1[3], c2[3], c3[3], c4[3]}};
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.17, &tau; = B F, written generally: a thrust F<sub>i</sub> along the unit vector
d<sub>i</sub> applied at r<sub>i</sub> contributes the force d<sub>i</sub>F<sub>i</sub> and the moment
(r<sub>i</sub>&times;d<sub>i</sub>)F<sub>i</sub> about the body origin (Fossen 1994 §4.1.1).
With the default positions this reproduces the thesis' <code>matrix_f_2_tau</code>
(§3.6.3) exactly:</p>
<pre>  { 1,     1,     0,     0     }
  { 0,     0,     1,     0     }
  { 0,     0,     0,     1     }
  { 0,     0,    -0.07,  0.02  }
  {-0.1,  -0.1,   0,     0.022 }
  { 0.175,-0.215, 0.135, 0     }</pre>
</html>"));
end allocationMatrix;
