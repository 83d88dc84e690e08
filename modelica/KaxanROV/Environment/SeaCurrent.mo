within KaxanROV.Environment;
block SeaCurrent "Irrotational sea current: uniform, with a depth profile and a Gauss-Markov variation; body-frame current and relative velocity (thesis eq. 2.18-2.19)"
  parameter Data.Sea sea "Depth profile and random variation (default: none, the uniform current alone)";
  Interfaces.RealInput speed "Uniform current speed V_c, m/s";
  Interfaces.RealInput alpha "Angle of attack alpha_c of the uniform current, rad";
  Interfaces.RealInput beta "Sideslip angle beta_c of the uniform current, rad";
  Interfaces.RealInput eta[6] "Position and attitude of the vehicle";
  Interfaces.RealInput nu[6] "Body-frame velocity of the vehicle";
  Interfaces.RealInput R[3,3] "Body -> NED rotation J1(eta2) of the vehicle";
  Interfaces.RealOutput nu_c[6] "Current velocity in the body frame {u_c, v_c, w_c, 0, 0, 0}";
  Interfaces.RealOutput nu_r[6] "Velocity relative to the water, nu_r = nu - nu_c";
  Interfaces.RealOutput velocity[3] "Current velocity at the vehicle, NED {north, east, down}, m/s";
  Real uniform[3] "The uniform current, NED (eq. 2.19)";
  Real profile[3] "The depth profile's current at the vehicle's depth, NED";
  Real speedVariation "Gauss-Markov variation of the speed, m/s";
  Real alphaVariation "Gauss-Markov variation of the angle of attack, rad";
  Real betaVariation "Gauss-Markov variation of the horizontal direction, rad";
protected
  constant Real pi = 3.14159265358979323846;
  // 24 cosines per process; frequencies and phases from the seed (channels 1-2 speed, 3-4 alpha, 5-6 beta)
  parameter Real omegaSpeed[24] = {Functions.gaussMarkovFrequency(sea.seed, 1, 1, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 2, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 3, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 1, 4, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 5, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 6, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 1, 7, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 8, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 9, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 1, 10, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 11, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 12, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 1, 13, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 14, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 15, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 1, 16, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 17, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 18, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 1, 19, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 20, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 21, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 1, 22, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 23, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 1, 24, 24, sea.timeConstant)};
  parameter Real phaseSpeed[24] = {2*pi*Functions.randomUniform(sea.seed, 2, 1), 2*pi*Functions.randomUniform(sea.seed, 2, 2), 2*pi*Functions.randomUniform(sea.seed, 2, 3),
    2*pi*Functions.randomUniform(sea.seed, 2, 4), 2*pi*Functions.randomUniform(sea.seed, 2, 5), 2*pi*Functions.randomUniform(sea.seed, 2, 6),
    2*pi*Functions.randomUniform(sea.seed, 2, 7), 2*pi*Functions.randomUniform(sea.seed, 2, 8), 2*pi*Functions.randomUniform(sea.seed, 2, 9),
    2*pi*Functions.randomUniform(sea.seed, 2, 10), 2*pi*Functions.randomUniform(sea.seed, 2, 11), 2*pi*Functions.randomUniform(sea.seed, 2, 12),
    2*pi*Functions.randomUniform(sea.seed, 2, 13), 2*pi*Functions.randomUniform(sea.seed, 2, 14), 2*pi*Functions.randomUniform(sea.seed, 2, 15),
    2*pi*Functions.randomUniform(sea.seed, 2, 16), 2*pi*Functions.randomUniform(sea.seed, 2, 17), 2*pi*Functions.randomUniform(sea.seed, 2, 18),
    2*pi*Functions.randomUniform(sea.seed, 2, 19), 2*pi*Functions.randomUniform(sea.seed, 2, 20), 2*pi*Functions.randomUniform(sea.seed, 2, 21),
    2*pi*Functions.randomUniform(sea.seed, 2, 22), 2*pi*Functions.randomUniform(sea.seed, 2, 23), 2*pi*Functions.randomUniform(sea.seed, 2, 24)};
  parameter Real omegaAlpha[24] = {Functions.gaussMarkovFrequency(sea.seed, 3, 1, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 2, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 3, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 3, 4, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 5, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 6, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 3, 7, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 8, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 9, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 3, 10, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 11, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 12, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 3, 13, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 14, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 15, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 3, 16, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 17, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 18, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 3, 19, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 20, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 21, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 3, 22, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 23, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 3, 24, 24, sea.timeConstant)};
  parameter Real phaseAlpha[24] = {2*pi*Functions.randomUniform(sea.seed, 4, 1), 2*pi*Functions.randomUniform(sea.seed, 4, 2), 2*pi*Functions.randomUniform(sea.seed, 4, 3),
    2*pi*Functions.randomUniform(sea.seed, 4, 4), 2*pi*Functions.randomUniform(sea.seed, 4, 5), 2*pi*Functions.randomUniform(sea.seed, 4, 6),
    2*pi*Functions.randomUniform(sea.seed, 4, 7), 2*pi*Functions.randomUniform(sea.seed, 4, 8), 2*pi*Functions.randomUniform(sea.seed, 4, 9),
    2*pi*Functions.randomUniform(sea.seed, 4, 10), 2*pi*Functions.randomUniform(sea.seed, 4, 11), 2*pi*Functions.randomUniform(sea.seed, 4, 12),
    2*pi*Functions.randomUniform(sea.seed, 4, 13), 2*pi*Functions.randomUniform(sea.seed, 4, 14), 2*pi*Functions.randomUniform(sea.seed, 4, 15),
    2*pi*Functions.randomUniform(sea.seed, 4, 16), 2*pi*Functions.randomUniform(sea.seed, 4, 17), 2*pi*Functions.randomUniform(sea.seed, 4, 18),
    2*pi*Functions.randomUniform(sea.seed, 4, 19), 2*pi*Functions.randomUniform(sea.seed, 4, 20), 2*pi*Functions.randomUniform(sea.seed, 4, 21),
    2*pi*Functions.randomUniform(sea.seed, 4, 22), 2*pi*Functions.randomUniform(sea.seed, 4, 23), 2*pi*Functions.randomUniform(sea.seed, 4, 24)};
  parameter Real omegaBeta[24] = {Functions.gaussMarkovFrequency(sea.seed, 5, 1, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 2, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 3, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 5, 4, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 5, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 6, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 5, 7, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 8, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 9, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 5, 10, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 11, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 12, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 5, 13, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 14, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 15, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 5, 16, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 17, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 18, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 5, 19, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 20, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 21, 24, sea.timeConstant),
    Functions.gaussMarkovFrequency(sea.seed, 5, 22, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 23, 24, sea.timeConstant), Functions.gaussMarkovFrequency(sea.seed, 5, 24, 24, sea.timeConstant)};
  parameter Real phaseBeta[24] = {2*pi*Functions.randomUniform(sea.seed, 6, 1), 2*pi*Functions.randomUniform(sea.seed, 6, 2), 2*pi*Functions.randomUniform(sea.seed, 6, 3),
    2*pi*Functions.randomUniform(sea.seed, 6, 4), 2*pi*Functions.randomUniform(sea.seed, 6, 5), 2*pi*Functions.randomUniform(sea.seed, 6, 6),
    2*pi*Functions.randomUniform(sea.seed, 6, 7), 2*pi*Functions.randomUniform(sea.seed, 6, 8), 2*pi*Functions.randomUniform(sea.seed, 6, 9),
    2*pi*Functions.randomUniform(sea.seed, 6, 10), 2*pi*Functions.randomUniform(sea.seed, 6, 11), 2*pi*Functions.randomUniform(sea.seed, 6, 12),
    2*pi*Functions.randomUniform(sea.seed, 6, 13), 2*pi*Functions.randomUniform(sea.seed, 6, 14), 2*pi*Functions.randomUniform(sea.seed, 6, 15),
    2*pi*Functions.randomUniform(sea.seed, 6, 16), 2*pi*Functions.randomUniform(sea.seed, 6, 17), 2*pi*Functions.randomUniform(sea.seed, 6, 18),
    2*pi*Functions.randomUniform(sea.seed, 6, 19), 2*pi*Functions.randomUniform(sea.seed, 6, 20), 2*pi*Functions.randomUniform(sea.seed, 6, 21),
    2*pi*Functions.randomUniform(sea.seed, 6, 22), 2*pi*Functions.randomUniform(sea.seed, 6, 23), 2*pi*Functions.randomUniform(sea.seed, 6, 24)};
equation
  // a layer that is off costs next to nothing: the variations (functions of time alone) are
  // skipped by the equation's if, which rumoca evaluates lazily; the profile and the variation
  // of the sum return at once from inside (rumoca fixes the parameters of an if whose branches
  // depend on different states, WD001)
  uniform = Functions.currentNED(speed, alpha, beta);
  profile = Functions.currentProfile(eta[3], sea.profilePoints, sea.profileDepth, sea.profileSpeed, sea.profileAlpha, sea.profileBeta);
  speedVariation = if noEvent(sea.sigmaSpeed > 0) then Functions.sumOfCosines(time, omegaSpeed, phaseSpeed, sea.sigmaSpeed) else 0.0;
  alphaVariation = if noEvent(sea.sigmaAlpha > 0) then Functions.sumOfCosines(time, omegaAlpha, phaseAlpha, sea.sigmaAlpha) else 0.0;
  betaVariation = if noEvent(sea.sigmaBeta > 0) then Functions.sumOfCosines(time, omegaBeta, phaseBeta, sea.sigmaBeta) else 0.0;
  velocity = Functions.varyCurrent(uniform + profile, speedVariation, alphaVariation, betaVariation);
  nu_c = {R[1,1]*velocity[1] + R[2,1]*velocity[2] + R[3,1]*velocity[3],
          R[1,2]*velocity[1] + R[2,2]*velocity[2] + R[3,2]*velocity[3],
          R[1,3]*velocity[1] + R[2,3]*velocity[2] + R[3,3]*velocity[3],
          0.0, 0.0, 0.0};
  nu_r = nu - nu_c;
  annotation(Documentation(info="<html>
<p>Thesis §2.4: the current's earth-fixed velocity &nu;<sub>c</sub><sup>E</sup> is rotated into
the body frame by eq. 2.19, &nu;<sub>c</sub> = [J<sub>1</sub><sup>T</sup>(&eta;<sub>2</sub>)
&nu;<sub>c</sub><sup>E</sup>; 0, 0, 0] (J<sub>1</sub> is orthogonal; the current is irrotational),
and &nu;<sub>r</sub> = &nu; - &nu;<sub>c</sub> (eq. 2.18). Here &nu;<sub>c</sub><sup>E</sup> is built
in three layers (the thesis' future work, §6.3: a current that changes during the run, more than
one current):</p>
<ol>
<li>the <b>uniform</b> current of the inputs <code>speed</code>, <code>alpha</code>, <code>beta</code>
(<code>Functions.currentNED</code>; a scenario's schedule and the instructor move it);</li>
<li>plus the <b>depth profile</b> of <code>sea</code> at the vehicle's depth z = &eta;<sub>3</sub>
(<code>Functions.currentProfile</code>: interpolated between its rows, constant beyond its ends);</li>
<li>the sum's speed, angle of attack and sideslip each varied by a stationary first-order
<b>Gauss-Markov</b> process of standard deviation <code>sea.sigma*</code> and correlation time
<code>sea.timeConstant</code> (<code>Functions.sumOfCosines</code> with the frequencies of
<code>Functions.gaussMarkovFrequency</code>; <code>Functions.varyCurrent</code>), a pure function
of time and <code>sea.seed</code>.</li>
</ol>
<p>With the defaults of <code>Data.Sea</code> (no profile, no variation) the current is the
uniform one bit for bit. The model keeps the thesis' assumption d&nu;<sub>c</sub><sup>E</sup>/dt
&asymp; 0 in the added mass (a varying current acts through the relative velocity only): right for
variations slower than the vehicle's response, which a time constant of tens of seconds is. The
current is evaluated at the vehicle's centre of gravity: the whole vehicle (0.5 m tall) feels the
current of that depth.</p>
</html>"));
end SeaCurrent;
