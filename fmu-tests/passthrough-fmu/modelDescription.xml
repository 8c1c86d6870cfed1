<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written: the trivial pass-through FMU of benchmark 4 (issue 6). Same variable
     names and value references as CouplerDraftGear (24 Real inputs, 27 Real outputs);
     output k returns input (k mod 24), so the FMI calls are all it costs. -->
<fmiModelDescription fmiVersion="2.0" modelName="Passthrough" guid="{6d1f0c3e-3b0a-4e55-9d7e-0a55e7b10001}" description="Trivial pass-through with the CouplerDraftGear interface shape" generationTool="fmu-tests/passthrough-fmu" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Passthrough" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true"/>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="a.x" valueReference="0" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.y" valueReference="1" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.z" valueReference="2" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.roll" valueReference="3" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.pitch" valueReference="4" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.yaw" valueReference="5" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.vx" valueReference="6" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.vy" valueReference="7" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.vz" valueReference="8" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.wx" valueReference="9" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.wy" valueReference="10" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.wz" valueReference="11" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.x" valueReference="12" causality="input" variability="continuous"><Real start="-17.312"/></ScalarVariable>
    <ScalarVariable name="b.y" valueReference="13" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.z" valueReference="14" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.roll" valueReference="15" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.pitch" valueReference="16" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.yaw" valueReference="17" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.vx" valueReference="18" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.vy" valueReference="19" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.vz" valueReference="20" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.wx" valueReference="21" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.wy" valueReference="22" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="b.wz" valueReference="23" causality="input" variability="continuous"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="a.Fx" valueReference="100" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.Fy" valueReference="101" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.Fz" valueReference="102" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.Mx" valueReference="103" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.My" valueReference="104" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.Mz" valueReference="105" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.Fx" valueReference="106" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.Fy" valueReference="107" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.Fz" valueReference="108" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.Mx" valueReference="109" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.My" valueReference="110" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.Mz" valueReference="111" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="coupler.force" valueReference="112" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="coupler.compression" valueReference="113" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="coupler.compressionRate" valueReference="114" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.angle" valueReference="115" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.angle" valueReference="116" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.verticalAngle" valueReference="117" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.verticalAngle" valueReference="118" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.alignTorque" valueReference="119" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.alignTorque" valueReference="120" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.frictionForce" valueReference="121" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.frictionForce" valueReference="122" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="a.gearTravel" valueReference="123" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="b.gearTravel" valueReference="124" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="coupler.dissipatedPower" valueReference="125" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="coupler.dissipatedEnergy" valueReference="126" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
