within KaxanROV.Functions;
function tecnadyne520 "Static thrust of the Tecnadyne 520 thruster vs control voltage (thesis §3.5.1)"
  input Real V "Control voltage (saturated to +-5 V inside), V";
  output Real F "Thrust, N (positive = forward)";
protected
  Real Vs = saturation(V, 5.0) "Control voltage saturated to +-5 V";
  Real v "Magnitude of the backward control voltage";
algorithm
  if noEvent(abs(Vs) < 0.75) then
    F := 0.0;
  elseif noEvent(Vs > 0) then
    F := ((((0.3529*Vs - 4.8631)*Vs + 25.1635)*Vs - 53.5595)*Vs + 50.0067)*Vs - 16.4616;
  else
    v := -Vs;
    if noEvent(v < 1.77) then
      F := 2.17783*(v - 0.75);
    elseif noEvent(v < 2) then
      F := 4.91053*(v - 1.77) + 2.22819;
    elseif noEvent(v < 2.14) then
      F := 9.99579*(v - 2) + 3.34228;
    elseif noEvent(v <= 2.39) then
      F := 4.70093;
    elseif noEvent(v < 2.87) then
      F := 18.05209*(v - 2.39) + 4.70093;
    elseif noEvent(v <= 3.12) then
      F := 13.38271;
    elseif noEvent(v < 4.36) then
      F := 17.89215*(v - 3.12) + 13.38271;
    else
      F := 34.29212*(v - 4.36) + 35.62382;
    end if;
    F := -F;
  end if;
  annotation(Documentation(info="<html>
<p>Tecnadyne model 520 (thrusters 1 and 2, back left/right), from the datasheet curves digitised
in thesis tables 3.16 and 3.18:</p>
<ul>
<li>control voltage saturated to &plusmn;5 V (the thruster's input range);</li>
<li>dead band |V| &lt; 0.75 V: F = 0;</li>
<li>forward, V &ge; 0.75 V: the degree-5 least-squares polynomial of eq. 3.13,
p<sub>5</sub>(V) = 0.3529V<sup>5</sup> - 4.8631V<sup>4</sup> + 25.1635V<sup>3</sup> -
53.5595V<sup>2</sup> + 50.0067V - 16.4616 (evaluated in Horner form); note
p<sub>5</sub>(0.75) = 0.077 N, so the forward curve starts with a 0.08 N step, and
p<sub>5</sub>(2.5) = 11.49 N (table 3.16: 11.87 N), p<sub>5</sub>(5) = 103.4 N;</li>
<li>backward, V &le; -0.75 V: the piecewise-linear Matlab code of §3.5.1 evaluated at -V and
negated (literally as printed, including its flat segments).</li>
</ul>
</html>"));
end tecnadyne520;
