within KaxanROV.Functions;
function varyCurrent "The current with its speed and direction varied: speed + dSpeed (not below 0), alpha + dAlpha, beta + dBeta"
  input Real v[3] "Mean current velocity, NED, m/s";
  input Real dSpeed "Variation of the speed, m/s";
  input Real dAlpha "Variation of the angle of attack, rad";
  input Real dBeta "Variation of the sideslip angle (horizontal direction), rad";
  output Real w[3] "Varied current velocity, NED, m/s (v itself, bit for bit, when all three variations are 0)";
protected
  Real speed;
  Real alpha;
  Real beta;
algorithm
  w := v;
  if noEvent(dSpeed <> 0 or dAlpha <> 0 or dBeta <> 0) then
    speed := sqrt(v[1]^2 + v[2]^2 + v[3]^2);
    // eq. 2.19 inverted without dividing by the speed (a slack mean has alpha = beta = 0: north)
    alpha := atan2(v[3], v[1]);
    beta := atan2(v[2], sqrt(v[1]^2 + v[3]^2));
    w := currentNED(noEvent(max(0.0, speed + dSpeed)), alpha + dAlpha, beta + dBeta);
  end if;
  annotation(Documentation(info="<html>
<p>The mean current's speed V<sub>c</sub> and angles &alpha;<sub>c</sub>, &beta;<sub>c</sub> (eq. 2.19
inverted) plus their variations, back to a velocity: the form of UUV Simulator's and DAVE's
Gauss-Markov current, where speed and the two angles are each a first-order process about their
mean. A negative speed is clipped to slack water.</p>
</html>"));
end varyCurrent;
