<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="lag3" instantiationToken="{b1d8c0a4-2a55-4a7e-8f3e-lag3-fmi3-0001}"
  description="First-order lag T y' = K u - y, FMI 3.0 co-simulation (native C, written by the ftc-fmu test suite)"
  generationTool="hand-written" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="lag3" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"
    canSerializeFMUState="false" hasEventMode="false"/>
  <UnitDefinitions><Unit name="s"><BaseUnit s="1"/></Unit></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="100" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="u" valueReference="0" causality="input" variability="continuous" start="0" description="input"/>
    <Float64 name="y" valueReference="1" causality="output" variability="continuous" initial="calculated" description="lag output"/>
    <Float64 name="K" valueReference="2" causality="parameter" variability="fixed" start="2" min="-100" max="100" description="gain"/>
    <Float64 name="T" valueReference="3" causality="parameter" variability="fixed" start="0.5" min="1e-6" max="1e6" unit="s" description="time constant"/>
    <Float64 name="fail_at" valueReference="4" causality="parameter" variability="fixed" start="1e300" unit="s" description="doStep fails from this time on"/>
    <Float64 name="y0" valueReference="6" causality="parameter" variability="fixed" start="0" description="initial output"/>
    <Int32 name="fail_status" valueReference="7" causality="parameter" variability="fixed" start="3" min="2" max="4" description="status of the injected failure"/>
    <Float64 name="terminate_at" valueReference="8" causality="parameter" variability="fixed" start="1e300" unit="s" description="doStep asks to end the simulation from this time on"/>
    <Boolean name="hold" valueReference="10" causality="input" variability="discrete" start="false" description="hold y"/>
    <UInt16 name="steps" valueReference="11" causality="output" variability="discrete" initial="calculated" description="doSteps done, modulo 65536"/>
    <Boolean name="positive" valueReference="12" causality="output" variability="discrete" initial="calculated" description="y &gt; 0"/>
    <Float32 name="ku" valueReference="13" causality="output" variability="continuous" initial="calculated" description="K u (direct feedthrough)"/>
    <String name="label" valueReference="14" causality="parameter" variability="fixed" description="a text"><Start value="lag3"/></String>
    <Int64 name="count_start" valueReference="15" causality="parameter" variability="fixed" start="0" description="initial count"/>
    <Int64 name="count" valueReference="16" causality="output" variability="discrete" initial="calculated" description="count_start + doSteps done"/>
    <Int8 name="level" valueReference="17" causality="input" variability="discrete" start="0" description="offset of the target"/>
    <Binary name="blob" valueReference="18" causality="parameter" variability="fixed" description="an FMI 3.0 Binary parameter (the orchestrator does not exchange it)"><Start value="00ff"/></Binary>
    <Float64 name="gains" valueReference="19" causality="parameter" variability="fixed" start="1 2 3" description="an array parameter (the orchestrator does not exchange arrays)"><Dimension start="3"/></Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies="0"/>
    <Output valueReference="16" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="16"/>
  </ModelStructure>
</fmiModelDescription>
