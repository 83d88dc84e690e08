within KaxanROV.Functions;
function tecnadyne540 "Static thrust of the Tecnadyne 540 thruster vs control voltage (thesis §3.5.2)"
  input Real V "Control voltage (saturated to +-5 V inside), V";
  output Real F "Thrust, N (positive = forward)";
protected
  Real Vs = saturation(V, 5.0) "Control voltage saturated to +-5 V";
  Real v "Magnitude of the backward control voltage";
algorithm
  if noEvent(abs(Vs) < 0.75) then
    F := 0.0;
  elseif noEvent(Vs > 0) then
    if noEvent(Vs < 1.5) then
      F := 4.35168*(Vs - 0.75);
    elseif noEvent(Vs < 2) then
      F := 7.10521*(Vs - 1.5) + 3.26376;
    elseif noEvent(Vs < 3.14) then
      F := 17.75749*(Vs - 2) + 6.81636;
    elseif noEvent(Vs < 3.37) then
      F := 38.63767*(Vs - 3.14) + 27.00411;
    elseif noEvent(Vs < 3.62) then
      F := 18.29152*(Vs - 3.37) + 36.08408;
    elseif noEvent(Vs < 3.75) then
      F := 29.99730*(Vs - 3.62) + 40.68596;
    elseif noEvent(Vs < 3.89) then
      F := 41.16006*(Vs - 3.75) + 44.48222;
    elseif noEvent(Vs < 4.12) then
      F := 54.51030*(Vs - 3.89) + 50.26699;
    elseif noEvent(Vs < 4.25) then
      F := 17.82614*(Vs - 4.12) + 63.02336;
    elseif noEvent(Vs < 4.38) then
      F := 11.42990*(Vs - 4.25) + 65.25945;
    else
      F := 56.22027*(Vs - 4.38) + 66.72333;
    end if;
  else
    v := -Vs;
    if noEvent(v < 1.74) then
      F := 4.69764*(v - 0.75);
    elseif noEvent(v < 2) then
      F := 8.58034*(v - 1.74) + 4.66995;
    elseif noEvent(v < 2.13) then
      F := 17.29162*(v - 2) + 6.86561;
    elseif noEvent(v < 2.63) then
      F := 9.23392*(v - 2.13) + 9.16918;
    elseif noEvent(v < 2.87) then
      F := 18.84497*(v - 2.63) + 13.76064;
    elseif noEvent(v < 3.88) then
      F := 35.60973*(v - 2.87) + 18.33641;
    elseif noEvent(v < 4.13) then
      F := 50.75553*(v - 3.88) + 54.23024;
    elseif noEvent(v < 4.38) then
      F := 21.64278*(v - 4.13) + 66.72333;
    elseif noEvent(v < 4.64) then
      F := 52.36117*(v - 4.38) + 72.13497;
    else
      F := 13.96002*(v - 4.64) + 85.69352;
    end if;
    F := -F;
  end if;
  annotation(Documentation(info="<html>
<p>Tecnadyne model 540 (thruster 3, lateral, and thruster 4, vertical), from the datasheet curves
digitised in thesis tables 3.19 and 3.20: control voltage saturated to &plusmn;5 V, dead band
|V| &lt; 0.75 V, and for both directions the piecewise-linear Matlab code of §3.5.2 (the backward
branch evaluated at -V and negated), literally as printed. At the limits F(5 V) = 101.58 N and
F(-5 V) = -90.72 N.</p>
</html>"));
end tecnadyne540;
