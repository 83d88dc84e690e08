within KaxanROV.Functions;
function cross "Cross product a x b"
  input Real a[3] "First vector";
  input Real b[3] "Second vector";
  output Real c[3] "a x b";
algorithm
  c := {a[2]*b[3] - a[3]*b[2], a[3]*b[1] - a[1]*b[3], a[1]*b[2] - a[2]*b[1]};
  annotation(Documentation(info="<html>
<p>Vector product, c = a &times; b = S(a) b (thesis eq. 2.12).</p>
</html>"));
end cross;
