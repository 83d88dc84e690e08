within KaxanROV.Functions;
function randomUniform "k-th number in [0, 1) of the pseudo-random sequence (seed, channel): Wichmann-Hill, exact in double precision"
  input Integer seed "Seed of the run (0 .. 1000000)";
  input Integer channel "Which sequence of the run (one per use: 1, 2, ...)";
  input Integer k "Position in the sequence, 1, 2, ...";
  output Real u "Uniform in [0, 1)";
protected
  Real s = seed "The seed as a Real: the products below stay below 2^53, so they are exact";
  Real c = channel;
  Real s1;
  Real s2;
  Real s3;
algorithm
  // three starting values, each a different quadratic in (seed, channel) modulo its prime: nearby
  // seeds and channels start far apart in every component generator
  s1 := 1 + mod(s*s + 97*s + 131*c*c + 7*c, 30268);
  s2 := 1 + mod(3*s*s + 59*s + 17*c*c + 101*c + 7, 30306);
  s3 := 1 + mod(5*s*s + 13*s + 3*c*c + 61*c + 13, 30322);
  for i in 1:k + 3 loop
    s1 := mod(171*s1, 30269);
    s2 := mod(172*s2, 30307);
    s3 := mod(170*s3, 30323);
  end for;
  u := mod(s1/30269 + s2/30307 + s3/30323, 1.0);
  annotation(Documentation(info="<html>
<p>Wichmann and Hill (1982), <i>Algorithm AS 183: an efficient and portable pseudo-random number
generator</i>, Applied Statistics 31(2): three multiplicative congruential generators with the
prime moduli 30269, 30307, 30323 and multipliers 171, 172, 170, combined as the fractional part of
the sum of their ratios (period about 6.95&middot;10<sup>12</sup>). Every product is below
2<sup>53</sup>, and <code>mod</code> of such integers is exact in IEEE double precision, so the
sequence is the same on every platform and in every tool: a pure function of (seed, channel, k),
without a state and without an event. The three generators start from quadratics in the seed and
the channel (warmed up by three steps), so seeds 1 and 2 give unrelated sequences.</p>
<p>Used for parameters only (the frequencies and phases of <code>sumOfCosines</code>), so the
O(k) loop runs when the parameters are applied, not during integration.</p>
</html>"));
end randomUniform;
