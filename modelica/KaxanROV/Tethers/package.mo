within KaxanROV;
package Tethers "The umbilical between a surface point and the vehicle: a lumped-mass cable for co-simulation"
  annotation(Documentation(info="<html>
<p>The thesis' future work (§6.3) asks for more than one vehicle model in the training platform;
the first thing an ROV is coupled to is its umbilical. <code>LumpedCable</code> is a lumped-mass cable
(Fossen's and Buckham's standard form for ROV tethers): n straight elastic segments, the mass of
each segment lumped in the nodes between them, drag on each node from the water's relative
velocity. It is exported alone (<code>Export.Tether</code> &rarr; <code>fmus/Tether.fmu</code>)
and coupled to <code>fmus/KaxanROV.fmu</code> by a co-simulation master through the vehicle's
attachment point (systems/kaxan-tether.xml).</p>
</html>"));
end Tethers;
