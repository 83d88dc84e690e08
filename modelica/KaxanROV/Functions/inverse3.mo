within KaxanROV.Functions;
function inverse3 "Inverse of a 3x3 matrix by its adjugate"
  input Real A[3,3] "Non-singular matrix";
  output Real X[3,3] "Inverse of A";
protected
  Real c[3,3] = {{A[2,2]*A[3,3] - A[2,3]*A[3,2], A[2,3]*A[3,1] - A[2,1]*A[3,3], A[2,1]*A[3,2] - A[2,2]*A[3,1]},
                 {A[1,3]*A[3,2] - A[1,2]*A[3,3], A[1,1]*A[3,3] - A[1,3]*A[3,1], A[1,2]*A[3,1] - A[1,1]*A[3,2]},
                 {A[1,2]*A[2,3] - A[1,3]*A[2,2], A[1,3]*A[2,1] - A[1,1]*A[2,3], A[1,1]*A[2,2] - A[1,2]*A[2,1]}} "Cofactors of A";
  Real det = A[1,1]*c[1,1] + A[1,2]*c[1,2] + A[1,3]*c[1,3] "Determinant of A (expansion along row 1)";
algorithm
  X := {{c[1,1]/det, c[2,1]/det, c[3,1]/det},
        {c[1,2]/det, c[2,2]/det, c[3,2]/det},
        {c[1,3]/det, c[2,3]/det, c[3,3]/det}};
  annotation(Documentation(info="<html>
<p>A<sup>-1</sup> = adj(A)/det(A), the adjugate being the transposed matrix of cofactors
c<sub>ij</sub> = (-1)<sup>i+j</sup> M<sub>ij</sub> (Cramer's rule). Exact in closed form, with no
loop, for the 3&times;3 blocks of <code>inverse6</code>; a singular A divides by zero.</p>
</html>"));
end inverse3;
