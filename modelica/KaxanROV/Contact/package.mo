within KaxanROV;
package Contact "Penalty contact of the vehicle with the seabed and with structures (event-free)"
  annotation(Documentation(info="<html>
<p>Contact as the thesis' future work asks for (§6.3, \"collision algorithms to prevent the ROV
from passing through the buildings and structures\"): penalty forces from the penetration of
the vehicle's bounding box, with damping that ramps in over the first millimetre so the force is
continuous, and regularised Coulomb friction. Nothing switches discretely, so the FMU needs no
events (rumoca's profile) and the co-simulation step's error control resolves the impacts.</p>
<ul>
<li><code>Seabed</code>: an inclined plane against the eight corners of the box.</li>
<li><code>VerticalCylinders</code>: vertical cylinders (the oil platform's legs) against the
outline of the box.</li>
</ul>
</html>"));
end Contact;
