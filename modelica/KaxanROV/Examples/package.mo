within KaxanROV;
package Examples "Example simulations of the KAXAN (thesis §3.6.6, ch. 4-5)"
  annotation(Documentation(info="<html>
<p>Short runnable models, each with an <code>experiment</code> annotation and a note on what to
look at. They drive <code>Vehicles.Kaxan</code> with constant or slowly ramped inputs (no events,
as rumoca's FMI profile requires).</p>
</html>"));
end Examples;
