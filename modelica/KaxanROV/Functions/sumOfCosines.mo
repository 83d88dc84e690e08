within KaxanROV.Functions;
function sumOfCosines "A stationary Gaussian process of standard deviation sigma as a sum of cosines: a pure function of time"
  input Real t "Time, s";
  input Real omega[:] "Angular frequencies, rad/s (gaussMarkovFrequency)";
  input Real phase[size(omega, 1)] "Phases, rad";
  input Real sigma "Standard deviation; 0: the process is 0 and no cosine is evaluated";
  output Real y;
algorithm
  y := 0;
  if noEvent(sigma > 0) then
    for k in 1:size(omega, 1) loop
      if noEvent(omega[k] >= 0) then
        y := y + cos(omega[k]*t + phase[k]);
      end if;
    end for;
    y := sigma*sqrt(2.0/size(omega, 1))*y;
  end if;
  annotation(Documentation(info="<html>
<p>y(t) = &sigma;&radic;(2/n) &Sigma;<sub>k</sub> cos(&omega;<sub>k</sub>t + &phi;<sub>k</sub>): its
mean square over time is &sigma;<sup>2</sup> for any frequencies, and with the frequencies of
<code>gaussMarkovFrequency</code> and phases uniform in [0, 2&pi;) its autocorrelation is that of a
first-order Gauss-Markov process. A deterministic function of time and the seed (through the
parameters), so a run repeats bit for bit, in every FMI tool, after a rewind or a restored FMU
state, and it needs neither events nor a noise input (rumoca 0.10.2 has no clocks and no external
C). Unlike a filter driven by noise it is stationary from t = 0. (The inner <code>if</code> is
always true: it is how rumoca 0.10.2 accepts an array indexed by the loop variable here.)</p>
</html>"));
end sumOfCosines;
