within KaxanROV.Functions;
function currentNED "Earth-fixed current velocity from speed, angle of attack and sideslip (thesis eq. 2.19)"
  input Real Vc "Current speed V_c, m/s";
  input Real alpha "Angle of attack alpha_c of the current, rad";
  input Real beta "Sideslip angle beta_c of the current, rad";
  output Real v[3] "Current velocity in NED {north, east, down}, m/s";
algorithm
  v := {Vc*cos(alpha)*cos(beta), Vc*sin(beta), Vc*sin(alpha)*cos(beta)};
  annotation(Documentation(info="<html>
<p>Thesis §2.4 (Fossen 1994 §3.5.2): &nu;<sub>c</sub><sup>E</sup> = V<sub>c</sub>
[cos&alpha; cos&beta;, sin&beta;, sin&alpha; cos&beta;]<sup>T</sup>. A horizontal current
(&alpha; = 0) flows towards the compass direction &beta;.</p>
</html>"));
end currentNED;
