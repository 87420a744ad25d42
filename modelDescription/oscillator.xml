<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="oscillator"
  guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  description="Damped oscillator m x&apos;&apos; + c x&apos; + k x = F with an exact step; tests the FMI export layer"
  author="mrd-aas project"
  version="0.1.0"
  generationTool="fmi2-export (mrd-aas)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="oscillator"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events and information"/>
    <Category name="logStatusWarning" description="Messages behind fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages behind fmi2Discard"/>
    <Category name="logStatusError" description="Messages behind fmi2Error and fmi2Fatal"/>
    <Category name="logCalls" description="Every FMI function call (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="m" valueReference="0" description="Mass" causality="parameter" variability="fixed">
      <Real unit="kg" start="1.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="k" valueReference="1" description="Spring stiffness" causality="parameter" variability="fixed">
      <Real unit="N/m" start="39.47841760435743"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="c" valueReference="2" description="Damping coefficient (underdamped only: c^2 &lt; 4 k m)" causality="parameter" variability="fixed">
      <Real unit="N.s/m" start="0.4"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="x0" valueReference="3" description="Initial position" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="v0" valueReference="4" description="Initial velocity" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="x_limit" valueReference="5" description="Test hook: a step that would end with |x| &gt; x_limit returns fmi2Discard" causality="parameter" variability="tunable">
      <Real unit="m" start="1000.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="panic_in_step" valueReference="0" description="Test hook: panic inside fmi2DoStep (the layer must catch it)" causality="parameter" variability="tunable">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="label" valueReference="0" description="Free text, to test string variables" causality="parameter" variability="fixed">
      <String start="oscillator"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="F" valueReference="6" description="External force, held over each step" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="x" valueReference="7" description="Position" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="v" valueReference="8" description="Velocity" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="a" valueReference="9" description="Acceleration at the current state and input (direct feedthrough of F)" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="steps" valueReference="0" description="Number of completed steps" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies="9"/>
      <Unknown index="13" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
