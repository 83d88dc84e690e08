<?xml version="1.0" encoding="utf-8"?>
<!-- KAXAN flown by the thesis' depth and heading PIDs as a controller FMU of their own
     (fmus/KaxanAutopilot.fmu) in place of the vehicle's built-in holds, which are off here: the
     autopilot reads the vehicle's pose and rates, and drives thrusters 3 and 4 (1 and 2 stay the
     operator's). Its initial values are the thesis' test mode (Z_d = 5 m, psi_d = 0, both holds on,
     V1 = V2 = 2.5 V); kaxan run - -system takes them as the operator's start and the file's 10 ms step.
     In libcosim and kaxan validate - -system the same file runs as it is (Jacobi). -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="vehicle" source="../fmus/KaxanROV.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="depth_hold"><Boolean value="false"/></InitialValue>
        <InitialValue variable="heading_hold"><Boolean value="false"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="autopilot" source="../fmus/KaxanAutopilot.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="depth_ref"><Real value="5.0"/></InitialValue>
        <InitialValue variable="heading_ref"><Real value="0.0"/></InitialValue>
        <InitialValue variable="depth_hold"><Boolean value="true"/></InitialValue>
        <InitialValue variable="heading_hold"><Boolean value="true"/></InitialValue>
        <InitialValue variable="V1_pad"><Real value="2.5"/></InitialValue>
        <InitialValue variable="V2_pad"><Real value="2.5"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection><Variable simulator="vehicle" name="z"/><Variable simulator="autopilot" name="z"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="psi"/><Variable simulator="autopilot" name="psi"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="phi"/><Variable simulator="autopilot" name="phi"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="theta"/><Variable simulator="autopilot" name="theta"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="u"/><Variable simulator="autopilot" name="u"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="v"/><Variable simulator="autopilot" name="v"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="w"/><Variable simulator="autopilot" name="w"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="r"/><Variable simulator="autopilot" name="r"/></VariableConnection>
    <VariableConnection><Variable simulator="autopilot" name="V1_cmd"/><Variable simulator="vehicle" name="V1_cmd"/></VariableConnection>
    <VariableConnection><Variable simulator="autopilot" name="V2_cmd"/><Variable simulator="vehicle" name="V2_cmd"/></VariableConnection>
    <VariableConnection><Variable simulator="autopilot" name="V3_cmd"/><Variable simulator="vehicle" name="V3_cmd"/></VariableConnection>
    <VariableConnection><Variable simulator="autopilot" name="V4_cmd"/><Variable simulator="vehicle" name="V4_cmd"/></VariableConnection>
  </Connections>
</OspSystemStructure>
