within KaxanROV.Functions;
function skew "Skew-symmetric cross-product matrix S(lambda) (thesis eq. 2.12)"
  input Real lambda[3] "Vector lambda";
  output Real S[3,3] "S(lambda), with S(lambda)*a = cross(lambda, a)";
algorithm
  S := {{0.0, -lambda[3], lambda[2]},
        {lambda[3], 0.0, -lambda[1]},
        {-lambda[2], lambda[1], 0.0}};
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.12 (Fossen 1994 eq. 2.46): S(&lambda;) = -S(&lambda;)<sup>T</sup> and
S(&lambda;) a = &lambda; &times; a.</p>
</html>"));
end skew;
