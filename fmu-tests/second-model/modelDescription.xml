<?xml version="1.0" encoding="UTF-8"?>
<!-- Written by hand: build/ generates the coupler's description from its variables.toml only. -->
<fmiModelDescription fmiVersion="2.0" modelName="SecondModel" guid="{2f6b3c1e-8d4a-4f0e-9b7a-5ec0d0a0de01}" description="y = gain*u, exported through coupler_draft_gear's runtime and FMI 2.0 skin" generationTool="hand" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="SecondModel" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusDiscard" description="Discards"/>
    <Category name="logStatusError" description="Errors"/>
    <Category name="logStatusFatal" description="Fatal errors"/>
    <Category name="logCalls" description="Every FMI function call"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="gain" valueReference="0" description="Gain" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="1" description="Input" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="2" description="Output gain*u" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="2" dependenciesKind="dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
