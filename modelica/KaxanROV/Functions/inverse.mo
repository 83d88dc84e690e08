within KaxanROV.Functions;
function inverse "Inverse of a square matrix by Gauss-Jordan elimination with partial pivoting"
  input Real A[:, size(A, 1)] "Square, non-singular matrix";
  output Real X[size(A, 1), size(A, 1)] "Inverse of A";
protected
  Real W[size(A, 1), size(A, 1)] "A, reduced to the identity by the row operations";
  Integer pivot "Row of the largest pivot candidate";
  Real swap "Element being exchanged";
  Real factor "Elimination factor";
algorithm
  W := A;
  X := zeros(size(A, 1), size(A, 1));
  for i in 1:size(A, 1) loop
    X[i, i] := 1.0;
  end for;
  for k in 1:size(A, 1) loop
    pivot := k;
    for i in k + 1:size(A, 1) loop
      if noEvent(abs(W[i, k]) > abs(W[pivot, k])) then
        pivot := i;
      end if;
    end for;
    for j in 1:size(A, 1) loop
      swap := W[k, j];
      W[k, j] := W[pivot, j];
      W[pivot, j] := swap;
      swap := X[k, j];
      X[k, j] := X[pivot, j];
      X[pivot, j] := swap;
    end for;
    factor := W[k, k];
    for j in 1:size(A, 1) loop
      W[k, j] := W[k, j]/factor;
      X[k, j] := X[k, j]/factor;
    end for;
    for i in 1:size(A, 1) loop
      if i <> k then
        factor := W[i, k];
        for j in 1:size(A, 1) loop
          W[i, j] := W[i, j] - factor*W[k, j];
          X[i, j] := X[i, j] - factor*X[k, j];
        end for;
      end if;
    end for;
  end for;
  annotation(Documentation(info="<html>
<p>Gauss-Jordan elimination on [A, I] with partial (row) pivoting: each column's largest
remaining element becomes the pivot, its row is scaled to 1 and the column is cleared in every
other row, so the identity half turns into A<sup>-1</sup> (Golub &amp; Van Loan, Matrix
Computations, &sect;3.4). Used for parameters only: <code>Mechanics.RigidBody</code> inverts its
constant inertia matrix once (when its parameters change), not at every model evaluation. A
singular A gives a division by zero (no pivot is checked against a threshold).</p>
<p>The work matrix is kept as two n&times;n matrices (A's copy and the growing inverse) rather
than one n&times;2n block: rumoca 0.10.2 cannot generate C for an element read at a computed
column offset of a protected matrix in a function (see <code>UsersGuide.RumocaNotes</code>).</p>
</html>"));
end inverse;
