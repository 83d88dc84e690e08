within KaxanROV.Mechanics;
block AttachmentPoint "A point fixed on the vehicle where another system (a tether) applies a force: its NED position and velocity, and the body load of the force"
  parameter Types.Position r[3] "Attachment point in the body frame";
  Interfaces.RealInput eta[6] "Position and attitude of the vehicle";
  Interfaces.RealInput nu[6] "Body velocity of the vehicle";
  Interfaces.RealInput R[3,3] "Body -> NED rotation J1(eta2) of the vehicle, eq. 2.4";
  Interfaces.RealInput force[3] "Force applied at the point, NED frame, N";
  Interfaces.RealOutput position[3] "Position of the point, NED, m";
  Interfaces.RealOutput velocity[3] "Velocity of the point, NED, m/s";
  Interfaces.RealOutput tau[6] "Load of the force on the vehicle, body frame {X, Y, Z, K, M, N}";
protected
  Real fb[3] "The force in the body frame";
equation
  position = {eta[1], eta[2], eta[3]} + R*r;
  velocity = R*({nu[1], nu[2], nu[3]} + Functions.cross({nu[4], nu[5], nu[6]}, r));
  fb = transpose(R)*force;
  tau = cat(1, fb, Functions.cross(r, fb));
  annotation(Documentation(info="<html>
<p>The coupling point of a co-simulated system (e.g. <code>Tethers.LumpedCable</code> as fmus/Tether.fmu): p = &eta;<sub>1</sub> +
J<sub>1</sub>(&eta;<sub>2</sub>) r, v = J<sub>1</sub>(&nu;<sub>1</sub> + &nu;<sub>2</sub> &times; r)
(thesis eq. 2.4, 2.9), and a force f given in NED acts on the vehicle as
&tau; = [J<sub>1</sub><sup>T</sup>f; r &times; J<sub>1</sub><sup>T</sup>f].</p>
</html>"));
end AttachmentPoint;
