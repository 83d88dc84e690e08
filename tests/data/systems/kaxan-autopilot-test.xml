<?xml version="1.0" encoding="utf-8"?>
<!-- The tests' own vehicle + controller system (issue 22; systems/kaxan-autopilot.xml is the
     shipped one): KaxanROV with its internal holds off and KaxanAutopilot (the thesis' PIDs as
     a controller FMU) connected by name, the thesis' test mode (Z_d = 5 m, psi_d = 0,
     V1 = V2 = 2.5 V) from the surface. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="vehicle" source="../../../fmus/KaxanROV.fmu">
      <InitialValues>
        <InitialValue variable="V1_cmd"><Real value="2.5"/></InitialValue>
        <InitialValue variable="V2_cmd"><Real value="2.5"/></InitialValue>
        <InitialValue variable="depth_hold"><Boolean value="false"/></InitialValue>
        <InitialValue variable="heading_hold"><Boolean value="false"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="autopilot" source="../../../fmus/KaxanAutopilot.fmu">
      <InitialValues>
        <InitialValue variable="depth_ref"><Real value="5.0"/></InitialValue>
        <InitialValue variable="heading_ref"><Real value="0.0"/></InitialValue>
        <InitialValue variable="depth_hold"><Boolean value="true"/></InitialValue>
        <InitialValue variable="heading_hold"><Boolean value="true"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection><Variable simulator="vehicle" name="z"/><Variable simulator="autopilot" name="z"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="psi"/><Variable simulator="autopilot" name="psi"/></VariableConnection>
    <VariableConnection><Variable simulator="autopilot" name="V3_cmd"/><Variable simulator="vehicle" name="V3_cmd"/></VariableConnection>
    <VariableConnection><Variable simulator="autopilot" name="V4_cmd"/><Variable simulator="vehicle" name="V4_cmd"/></VariableConnection>
  </Connections>
</OspSystemStructure>
