within KaxanROV.Data;
record Sea "The sea current beyond the uniform one: a depth profile and a random variation of speed and direction"
  // Depth profile (thesis §6.3 "more than one current"): up to 8 rows, depth -> speed, alpha, beta
  parameter Integer profilePoints(min = 0, max = 8) = 0 "Rows of the profile in use (0: no profile, the uniform current alone)";
  parameter Types.Position profileDepth[8] = {0, 0, 0, 0, 0, 0, 0, 0} "Depth of each row (NED z), strictly increasing over the rows in use";
  parameter Types.Velocity profileSpeed[8] = {0, 0, 0, 0, 0, 0, 0, 0} "Current speed at each row's depth";
  parameter Types.Angle profileAlpha[8] = {0, 0, 0, 0, 0, 0, 0, 0} "Angle of attack of the current at each row's depth";
  parameter Types.Angle profileBeta[8] = {0, 0, 0, 0, 0, 0, 0, 0} "Sideslip angle (compass direction it flows to) at each row's depth";
  // First-order Gauss-Markov variation of speed and direction (Functions.gaussMarkovFrequency)
  parameter Types.Velocity sigmaSpeed(min = 0) = 0 "Standard deviation of the speed's variation (0: none)";
  parameter Types.Angle sigmaAlpha(min = 0) = 0 "Standard deviation of the angle of attack's variation (0: none)";
  parameter Types.Angle sigmaBeta(min = 0) = 0 "Standard deviation of the horizontal direction's variation (0: none)";
  parameter Types.Time timeConstant(min = 1e-3) = 60 "Time constant (correlation time) of the variations";
  parameter Integer seed(min = 0, max = 1000000) = 1 "Seed of the variations: the same seed gives the same sea";
  annotation(Documentation(info="<html>
<p>What <code>Environment.SeaCurrent</code> adds to the uniform current of thesis §2.4 (the FMU's
inputs <code>current_speed/alpha/beta</code>, which a scenario's schedule and the instructor move):
a depth profile, added to it as a velocity, and a first-order Gauss-Markov variation of the
total's speed and direction about their mean. The defaults (no rows, zero deviations) are the
thesis' single uniform current, bit for bit.</p>
</html>"));
end Sea;
