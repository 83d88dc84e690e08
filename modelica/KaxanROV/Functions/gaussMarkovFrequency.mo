within KaxanROV.Functions;
function gaussMarkovFrequency "k-th of n angular frequencies whose cosines sum to a first-order Gauss-Markov process of time constant T"
  input Integer seed "Seed of the run";
  input Integer channel "Which sequence of the run";
  input Integer k "1 .. n";
  input Integer n "Number of cosines";
  input Real T(min = 1e-6) "Time constant (correlation time) of the process, s";
  output Real omega "rad/s";
protected
  constant Real pi = 3.14159265358979323846;
  Real u "Stratified uniform number in the k-th of n strata of [0, 1 - 1/(2n))";
algorithm
  u := (1 - 1/(2*n))*((k - 1) + randomUniform(seed, channel, k))/n;
  omega := tan(0.5*pi*u)/T;
  annotation(Documentation(info="<html>
<p>A first-order Gauss-Markov process x&#775; = -x/T + w (the slowly varying current of Fossen,
<i>Handbook of Marine Craft Hydrodynamics and Motion Control</i>, 2011, §8.3) has, when stationary, the variance &sigma;<sup>2</sup>, the
autocorrelation R(&tau;) = &sigma;<sup>2</sup> e<sup>-|&tau;|/T</sup> and the Lorentzian spectrum
S(&omega;) &prop; 1/(1 + &omega;<sup>2</sup>T<sup>2</sup>). Since e<sup>-|&tau;|/T</sup> is the
characteristic function of the Cauchy distribution of scale 1/T, a sum of n cosines
&sigma;&radic;(2/n) &Sigma; cos(&omega;<sub>k</sub>t + &phi;<sub>k</sub>) with |&omega;<sub>k</sub>|
drawn from that distribution and uniform phases has exactly that variance and, in the mean over
seeds, that autocorrelation (the spectral representation of a stationary process, Shinozuka and
Deodatis 1991); by the central limit theorem it is close to Gaussian (excess kurtosis -1.5/n).</p>
<p>The frequencies are drawn by inverting the half-Cauchy distribution function,
&omega; = tan(&pi;u/2)/T, at one stratified uniform number per stratum of [0, u<sub>max</sub>)
(stratified sampling: every realisation covers the whole spectrum, so even a single seed's
correlation follows e<sup>-|&tau;|/T</sup> closely). u<sub>max</sub> = 1 - 1/(2n) bounds the
highest frequency at about 4n/(&pi;T) (the process stays smooth enough for the integrator),
which takes the top 1/(2n) of the spectrum's power and spreads it over the rest: the mean
correlation differs from e<sup>-|&tau;|/T</sup> by less than 1/(2n) at every lag (0.014 at
&tau; = T/2, 0.007 at &tau; = T for n = 24; tests/test_sea.py measures it).</p>
</html>"));
end gaussMarkovFrequency;
