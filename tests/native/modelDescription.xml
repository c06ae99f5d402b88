<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="native_lag" guid="{6c1f0b1e-7d43-4e1b-9a3e-native-lag-01}"
  description="First-order lag T y' = K u - y (native C, written by the ftc-fmu test suite)"
  generationTool="hand-written" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="native_lag" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="s"/></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="K" valueReference="2" causality="parameter" variability="fixed"><Real start="2" min="-100" max="100"/></ScalarVariable>
    <ScalarVariable name="T" valueReference="3" causality="parameter" variability="fixed"><Real start="0.5" min="1e-6" max="1e6" unit="s"/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="4" causality="parameter" variability="fixed"><Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="nan_at" valueReference="5" causality="parameter" variability="fixed"><Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="y0" valueReference="6" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_status" valueReference="7" causality="parameter" variability="fixed"><Integer start="3" min="2" max="4"/></ScalarVariable>
    <ScalarVariable name="terminate_at" valueReference="8" causality="parameter" variability="fixed"><Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="busy" valueReference="9" causality="parameter" variability="fixed"><Real start="0" min="0" max="1" unit="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
