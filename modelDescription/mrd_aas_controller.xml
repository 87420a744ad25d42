<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="MRD-AAS ride-height controller"
  guid="{a6b5c93c-0c58-419b-8d66-18ead862b617}"
  description="Ride-height controller for a quarter car with an active air spring and an MR damper: the adaptive RBF-NN backstepping law with mass estimation and input-delay compensation of Sensors 2024, 24, 156 (law = adaptive), a hybrid-MPC surrogate (hmpc) and a PI baseline (pi). Inputs: measured height x1, velocity x2, spring pressure x3 and the height setpoint; outputs: the two valve duty cycles and the damper current. The RBF network in resources/rbf_network.json (6x9x4 Gaussian grid; another file with the network_file parameter) is trained by `harness train` on the damper test-bench data of the plant&apos;s default damper; online, only its weights adapt (gamma_w; switch off with adaptation = false)."
  author="mrd-aas project"
  version="0.1.0"
  generationTool="fmi2-export (mrd-aas)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="mrd_aas_controller"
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
    <Unit name="1/(m.s)"><BaseUnit m="-1" s="-1"/></Unit>
    <Unit name="1/A"><BaseUnit A="-1"/></Unit>
    <Unit name="1/kg"><BaseUnit kg="-1"/></Unit>
    <Unit name="1/m"><BaseUnit m="-1"/></Unit>
    <Unit name="1/m2"><BaseUnit m="-2"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="J/(kg.K)"><BaseUnit m="2" s="-2" K="-1"/></Unit>
    <Unit name="K"><BaseUnit K="1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.s/(m.A)"><BaseUnit kg="1" s="-1" A="-1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/A"><BaseUnit kg="1" m="1" s="-2" A="-1"/></Unit>
    <Unit name="Pa/bar"><BaseUnit factor="1e-5"/></Unit>
    <Unit name="W/(m2.K)"><BaseUnit kg="1" s="-3" K="-1"/></Unit>
    <Unit name="bar"><BaseUnit kg="1" m="-1" s="-2" factor="100000.0"/></Unit>
    <Unit name="bar/s"><BaseUnit kg="1" m="-1" s="-3" factor="100000.0"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg/s"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m.s"><BaseUnit m="1" s="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m/s3"><BaseUnit m="1" s="-3"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="s/(m.A)"><BaseUnit m="-1" s="1" A="-1"/></Unit>
    <Unit name="s/m"><BaseUnit m="-1" s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events and information"/>
    <Category name="logStatusWarning" description="Messages behind fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages behind fmi2Discard"/>
    <Category name="logStatusError" description="Messages behind fmi2Error and fmi2Fatal"/>
    <Category name="logCalls" description="Every FMI function call (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="x1" valueReference="0" description="Measured body height from the design position (up positive; the ride-height sensor&apos;s deflection in the default connection)" causality="input" variability="continuous">
      <Real unit="m" min="-1.0" max="1.0" start="0.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="x2" valueReference="1" description="Measured vertical velocity matching x1" causality="input" variability="continuous">
      <Real unit="m/s" min="-50.0" max="50.0" start="0.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="x3" valueReference="2" description="Measured air-spring pressure, absolute" causality="input" variability="continuous">
      <Real unit="bar" min="0.001" max="1000.0" start="5.4"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="height_setpoint" valueReference="3" description="Requested height; it may jump, the controller shapes it with the fourth-order filter (omega_ref)" causality="input" variability="continuous">
      <Real unit="m" min="-1.0" max="1.0" start="0.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="x_d_in" valueReference="4" description="Desired height, used only with reference_mode = direct" causality="input" variability="continuous">
      <Real unit="m" min="-1.0" max="1.0" start="0.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="x_d_dot_in" valueReference="5" description="First derivative of x_d_in (reference_mode = direct)" causality="input" variability="continuous">
      <Real unit="m/s" min="-100.0" max="100.0" start="0.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="x_d_ddot_in" valueReference="6" description="Second derivative of x_d_in (reference_mode = direct)" causality="input" variability="continuous">
      <Real unit="m/s2" min="-10000.0" max="10000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="x_d_dddot_in" valueReference="7" description="Third derivative of x_d_in (reference_mode = direct)" causality="input" variability="continuous">
      <Real unit="m/s3" min="-1000000.0" max="1000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="air_temperature" valueReference="8" description="Measured spring air temperature, used only with use_air_temperature = true" causality="input" variability="continuous">
      <Real unit="K" min="1.0" max="2000.0" start="293.15"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="law" valueReference="0" description="Control law: adaptive (the paper&apos;s RBF-NN backstepping), hmpc (hybrid-MPC surrogate of the paper&apos;s baseline), pi (PI with dead band)" causality="parameter" variability="fixed">
      <String start="adaptive"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="reference_mode" valueReference="1" description="Reference source: filter (height_setpoint through 1/(s/omega_ref+1)^4) or direct (inputs x_d_in .. x_d_dddot_in)" causality="parameter" variability="fixed">
      <String start="filter"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="network_enabled" valueReference="0" description="Use the RBF network term F_delta_hat (the network of network_file, default resources/rbf_network.json); false: the law without it" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="A_as" valueReference="9" description="Air-spring effective area" causality="parameter" variability="fixed">
      <Real unit="m2" min="0.0001" max="1.0" start="0.0072"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="h0" valueReference="10" description="Air-spring design height (model volume A_as*(h0 + x1))" causality="parameter" variability="fixed">
      <Real unit="m" min="0.01" max="2.0" start="0.2047"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="p_atm" valueReference="11" description="Atmospheric pressure" causality="parameter" variability="fixed">
      <Real unit="bar" min="0.1" max="2.0" start="1.0133"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="s_p" valueReference="12" description="Pascal per bar" causality="parameter" variability="fixed">
      <Real unit="Pa/bar" min="10000.0" max="1000000.0" start="100000.0"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="g" valueReference="13" description="Gravity" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0.1" max="100.0" start="9.807"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="gamma" valueReference="14" description="Ratio of specific heats of air" causality="parameter" variability="fixed">
      <Real min="1.05" max="1.67" start="1.4"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="R" valueReference="15" description="Specific gas constant of air" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="50.0" max="5000.0" start="287.1"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="f1" valueReference="16" description="Tanh damper model: yield force slope f = f1*I + f2" causality="parameter" variability="fixed">
      <Real unit="N/A" min="0.0" max="100000.0" start="160.88"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="f2" valueReference="17" description="Tanh damper model: yield force at 0 A" causality="parameter" variability="fixed">
      <Real unit="N" min="0.0" max="100000.0" start="32.8981"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="a1" valueReference="18" description="Tanh damper model: alpha = a1*I + a2" causality="parameter" variability="fixed">
      <Real unit="s/(m.A)" min="0.0" max="100000.0" start="1.8506"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="a2" valueReference="19" description="Tanh damper model: alpha at 0 A" causality="parameter" variability="fixed">
      <Real unit="s/m" min="0.0" max="100000.0" start="100.48"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="b1" valueReference="20" description="Tanh damper model: beta = b1*I + b2" causality="parameter" variability="fixed">
      <Real unit="1/A" min="0.0" max="1000.0" start="0.0819"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="b2" valueReference="21" description="Tanh damper model: beta at 0 A" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000.0" start="0.5245"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="c1" valueReference="22" description="Tanh damper model: c = c1*I + c2" causality="parameter" variability="fixed">
      <Real unit="N.s/(m.A)" min="0.0" max="1000000.0" start="651.23"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="c2" valueReference="23" description="Tanh damper model: viscous coefficient at 0 A" causality="parameter" variability="fixed">
      <Real unit="N.s/m" min="0.0" max="1000000.0" start="438.3"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="I_damper" valueReference="24" description="Damper coil current I: passed to the damper_current output and used by the damper model and the network input (0 A in the paper&apos;s runs)" causality="parameter" variability="fixed">
      <Real unit="A" min="0.0" max="20.0" start="0.0"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="sign_width" valueReference="25" description="x_w of s(x1) = tanh(x1/x_w) in the damper model; 0 gives the paper&apos;s sign(x1)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.0" max="0.1" start="0.002"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="damper_rate_position_term" valueReference="1" description="Include beta*s&apos;(x1)*x2 in the damper force rate (exact derivative of the smoothed model); false: velocity part only, as printed in the spec" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="P_r" valueReference="26" description="Reservoir pressure, absolute (controller&apos;s valve model)" causality="parameter" variability="fixed">
      <Real unit="bar" min="0.1" max="100.0" start="16.0"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="T_s" valueReference="27" description="Reservoir air temperature" causality="parameter" variability="fixed">
      <Real unit="K" min="100.0" max="600.0" start="293.15"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="T_nom" valueReference="28" description="Nominal spring air temperature (deflation conversion, quasi-static hmpc)" causality="parameter" variability="fixed">
      <Real unit="K" min="100.0" max="600.0" start="293.15"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="C_q" valueReference="29" description="Valve discharge coefficient" causality="parameter" variability="fixed">
      <Real min="0.0" max="1.0" start="0.08"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="S_x" valueReference="30" description="Valve orifice area" causality="parameter" variability="fixed">
      <Real unit="m2" min="0.0" max="0.01" start="1e-5"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="r_lam" valueReference="31" description="Pressure ratio above which the orifice law blends linearly to zero flow" causality="parameter" variability="fixed">
      <Real min="0.5" max="0.9999" start="0.999"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="omega_ref" valueReference="32" description="Corner frequency of the fourth-order setpoint filter" causality="parameter" variability="fixed">
      <Real unit="rad/s" min="0.001" max="1000.0" start="2.0"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="ref_rate_limit" valueReference="33" description="Rate limit on the setpoint before the filter (0: off)" causality="parameter" variability="fixed">
      <Real unit="m/s" min="0.0" max="10.0" start="0.0"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="ref_start_at_measured" valueReference="2" description="Start the setpoint filter at the first measured height (bumpless start); false: at the setpoint" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="meas_filter_hz" valueReference="34" description="Cut-off of the first-order low-pass on x1 and x2 (0: off)" causality="parameter" variability="fixed">
      <Real unit="Hz" min="0.0" max="100000.0" start="1.1892071150027212"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="k1" valueReference="35" description="Backstepping gain k1 (Table 2)" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000.0" start="4.6952537402198615"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="k2" valueReference="36" description="Backstepping gain k2 (Table 2)" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000.0" start="10.510136831077276"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="k3" valueReference="37" description="Backstepping gain k3 (Table 2)" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000.0" start="12.044410430641438"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="alpha_c" valueReference="38" description="Integral-error weight alpha in xi = e_n + alpha*e1 (Table 2)" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000.0" start="1.0"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="eps_r" valueReference="39" description="Robust term&apos;s epsilon_r (residual bound 0.2785*eps_r)" causality="parameter" variability="fixed">
      <Real min="1e-9" max="1000.0" start="0.000632698050810404"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="d_max" valueReference="40" description="Bound of the pressure disturbance used by the robust term" causality="parameter" variability="fixed">
      <Real unit="bar/s" min="0.0" max="100.0" start="0.02"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="tau_k" valueReference="41" description="Delay compensator horizon: z_a = integral of u over the last tau_k (0: off)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="1.0" start="0.02"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="lambda" valueReference="42" description="Mass estimator gain (SI), w_hat&apos; = lambda*e2*S" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000.0" start="4.999999999999999e-6"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="rho" valueReference="43" description="Smoothing of the projection of w_hat = 1/m_s_hat" causality="parameter" variability="fixed">
      <Real unit="1/kg" min="1e-12" max="0.01" start="1e-5"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="m_min" valueReference="44" description="Lower bound of the sprung-mass estimate" causality="parameter" variability="fixed">
      <Real unit="kg" min="1.0" max="5000.0" start="280.0"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="m_max" valueReference="45" description="Upper bound of the sprung-mass estimate" causality="parameter" variability="fixed">
      <Real unit="kg" min="1.0" max="5000.0" start="380.0"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="static_balance_start" valueReference="3" description="Start m_s_hat from the static balance A_as*s_p*(x3 - p_atm)/g at the first step (car at rest); false: from m_s_hat0" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="m_s_hat0" valueReference="46" description="Start value of m_s_hat when static_balance_start is false; also the nominal mass of hmpc then" causality="parameter" variability="fixed">
      <Real unit="kg" min="1.0" max="5000.0" start="330.0"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="adaptation" valueReference="4" description="Online adaptation of the network weights, W_hat&apos; = -gamma_w*e2*h/m_min" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="gamma_w" valueReference="47" description="Network weight adaptation gain gamma_w" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000000.0" start="10000.0"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="anti_windup" valueReference="5" description="Hold the integral e_n (adaptive) or the PI integral while a duty is clipped at 1" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="use_air_temperature" valueReference="6" description="Use the air_temperature input for the heat-flow estimate and the deflation conversion; false: Qdot_hat = 0 and T = T_nom" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="h_heat" valueReference="48" description="Heat transfer coefficient for Qdot_hat (use_air_temperature)" causality="parameter" variability="fixed">
      <Real unit="W/(m2.K)" min="0.0" max="100000.0" start="500.0"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="A_heat" valueReference="49" description="Heat exchange surface for Qdot_hat (use_air_temperature)" causality="parameter" variability="fixed">
      <Real unit="m2" min="0.0" max="10.0" start="0.0072"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="T_amb" valueReference="50" description="Ambient temperature for Qdot_hat (use_air_temperature)" causality="parameter" variability="fixed">
      <Real unit="K" min="100.0" max="600.0" start="293.15"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="hmpc_N" valueReference="0" description="hmpc horizon N in samples (3^N mode sequences are searched)" causality="parameter" variability="fixed">
      <Integer min="1" max="10" start="5"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="T_mpc" valueReference="51" description="hmpc sample time" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0001" max="10.0" start="0.02533562207822866"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="hmpc_q" valueReference="52" description="hmpc weight of the squared height error" causality="parameter" variability="fixed">
      <Real unit="1/m2" min="0.0" max="1000000000000.0" start="421696503.42858344"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="hmpc_r" valueReference="53" description="hmpc weight of an open valve per sample" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000000000.0" start="0.0010000000000000002"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="hmpc_s" valueReference="54" description="hmpc weight of a mode change" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000000000.0" start="0.011730417893739449"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="hmpc_model" valueReference="2" description="hmpc prediction model: body_mode (nominal mass, adiabatic spring, linear damper) or quasi_static (height from the air mass at the load pressure; no body dynamics)" causality="parameter" variability="fixed">
      <String start="body_mode"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="hmpc_substeps" valueReference="1" description="hmpc integration substeps per sample of the body-mode prediction" causality="parameter" variability="fixed">
      <Integer min="1" max="1000" start="5"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="pi_kp" valueReference="55" description="pi: duty per metre of height error" causality="parameter" variability="fixed">
      <Real unit="1/m" min="0.0" max="1000000.0" start="79.55824423897742"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="pi_ki" valueReference="56" description="pi: duty per metre-second of integrated error" causality="parameter" variability="fixed">
      <Real unit="1/(m.s)" min="0.0" max="1000000.0" start="79.78881062212236"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="pi_dead_band" valueReference="57" description="pi: dead band on |e1| (valves shut, integral held)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.0" max="1.0" start="0.000836109724039066"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="duty_inflate" valueReference="58" description="Duty cycle of the inflating valve (reservoir to spring), 0..1" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="duty_deflate" valueReference="59" description="Duty cycle of the deflating valve (spring to atmosphere), 0..1; never both non-zero" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="damper_current" valueReference="60" description="Damper current command (the damper_current parameter)" causality="output" variability="continuous">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="u" valueReference="61" description="Pressure-rate command (hmpc, pi: the rate their duties give by the valve model)" causality="output" variability="continuous">
      <Real unit="bar/s"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="x_d" valueReference="62" description="Shaped desired height" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="x_d_dot" valueReference="63" description="First derivative of x_d" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="x_d_ddot" valueReference="64" description="Second derivative of x_d" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="x_d_dddot" valueReference="65" description="Third derivative of x_d" causality="output" variability="continuous">
      <Real unit="m/s3"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="e1" valueReference="66" description="Height error x1 - x_d" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="e2" valueReference="67" description="Second backstepping error e2 = e1&apos; + k1*eta + xi (adaptive)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="e3" valueReference="68" description="Third backstepping error (adaptive)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="m_s_hat" valueReference="69" description="Sprung-mass estimate 1/p(w_hat) (hmpc, pi: the nominal mass)" causality="output" variability="continuous">
      <Real unit="kg"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="F_delta_hat" valueReference="70" description="Network estimate of the damper force the tanh model misses" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="z_a" valueReference="71" description="Delay compensator: integral of u over the last tau_k" causality="output" variability="continuous">
      <Real unit="bar"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="e_n" valueReference="72" description="Integral of e1 (adaptive) or the PI integral" causality="output" variability="continuous">
      <Real unit="m.s"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="F_damper_model" valueReference="73" description="Tanh model damper force at the measured state" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="mdot_des" valueReference="74" description="Demanded air-mass rate (positive into the spring)" causality="output" variability="continuous">
      <Real unit="kg/s"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="duty_saturated" valueReference="7" description="A duty was clipped at 1 in the last step" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="mode" valueReference="2" description="Valve mode of the last step: +1 inflate, 0 hold, -1 deflate" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="a_s" valueReference="75" description="Body acceleration (accelerometer; kinematic, up positive, 0 at rest), used only with pe_rate &gt; 0 and pe_accel = a_s_input or auto" causality="input" variability="continuous">
      <Real unit="m/s2" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="meas_filter_scope" valueReference="3" description="What the measurement low-pass (meas_filter_hz) feeds: all (x1, x2 filtered everywhere) or feedback (x1, x2 and S filtered for the feedback law; the estimators on the raw signals)" causality="parameter" variability="fixed">
      <String start="feedback"/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="pe_rate" valueReference="76" description="Rate of the prediction-error (composite) term of the mass estimator, w_hat&apos; += pe_rate*phi*eps/(phi^2 + 1 N^2) (0: off)" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0.0" max="1000.0" start="154.25748166313554"/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="pe_accel" valueReference="4" description="Acceleration of the prediction error: a_s_input (the a_s input), rate_derivative (filtered derivative of x2) or auto (a_s; if a_s reads exactly 0 since initialization while x2 moves by more than 0.01 m/s for 0.2 s, the rate derivative at pe_fallback_hz, with one warning)" causality="parameter" variability="fixed">
      <String start="auto"/>
    </ScalarVariable>
    <!-- 94 -->
    <ScalarVariable name="pe_filter_hz" valueReference="77" description="Corner of the second-order low-pass on both sides of the prediction error" causality="parameter" variability="fixed">
      <Real unit="Hz" min="0.001" max="100.0" start="5.0"/>
    </ScalarVariable>
    <!-- 95 -->
    <ScalarVariable name="sigma_mass" valueReference="78" description="Leakage (sigma-modification) of w_hat toward its start value (0: off)" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 96 -->
    <ScalarVariable name="sigma_nn" valueReference="79" description="Leakage of the network weights toward their trained values (0: off)" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 97 -->
    <ScalarVariable name="leak_e_mod" valueReference="8" description="e-modification: scale sigma_mass and sigma_nn by |e2|" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 98 -->
    <ScalarVariable name="e2_dead_zone" valueReference="80" description="Dead zone on e2 for the tracking-driven adaptation of m_s_hat and the network weights (0: off)" causality="parameter" variability="fixed">
      <Real min="0.0" max="100.0" start="0.5814279493407113"/>
    </ScalarVariable>
    <!-- 99 -->
    <ScalarVariable name="nn_weight_bound" valueReference="81" description="Largest change of a network weight from its trained value (0: no bound)" causality="parameter" variability="fixed">
      <Real unit="N" min="0.0" max="100000.0" start="50.0"/>
    </ScalarVariable>
    <!-- 100 -->
    <ScalarVariable name="mass_windup_limit" valueReference="9" description="Hold w_hat within 5*rho of the projection band (no windup beyond a mass bound)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 101 -->
    <ScalarVariable name="gains" valueReference="5" description="Gain preset: paper (Table 2 as printed, every robust-estimation switch off) or tuned (found by harness tune, docs/control.md section 8). It sets the defaults of the gains and switches; a parameter set to another value than its start value keeps it, in any order of the set calls" causality="parameter" variability="fixed">
      <String start="tuned"/>
    </ScalarVariable>
    <!-- 102 -->
    <ScalarVariable name="sched_r_lo" valueReference="82" description="Roughness scheduling: roughness (RMS of x2 above the measurement filter&apos;s corner) where the blend to the rough-road setting starts" causality="parameter" variability="fixed">
      <Real unit="m/s" min="0.0" max="10.0" start="0.03"/>
    </ScalarVariable>
    <!-- 103 -->
    <ScalarVariable name="sched_r_hi" valueReference="83" description="Roughness scheduling: roughness where the blend reaches the rough-road setting (filtered feedback, k*_rough); 0: off" causality="parameter" variability="fixed">
      <Real unit="m/s" min="0.0" max="10.0" start="0.08"/>
    </ScalarVariable>
    <!-- 104 -->
    <ScalarVariable name="sched_hz" valueReference="84" description="Roughness scheduling: corner of the low-pass on the squared rate" causality="parameter" variability="fixed">
      <Real unit="Hz" min="0.001" max="50.0" start="0.2"/>
    </ScalarVariable>
    <!-- 105 -->
    <ScalarVariable name="k1_rough" valueReference="85" description="Roughness scheduling: k1 on a rough road" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000.0" start="1.0"/>
    </ScalarVariable>
    <!-- 106 -->
    <ScalarVariable name="k2_rough" valueReference="86" description="Roughness scheduling: k2 on a rough road" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000.0" start="5.834131789773686"/>
    </ScalarVariable>
    <!-- 107 -->
    <ScalarVariable name="k3_rough" valueReference="87" description="Roughness scheduling: k3 on a rough road" causality="parameter" variability="fixed">
      <Real min="0.0" max="1000000.0" start="7.879904225539432"/>
    </ScalarVariable>
    <!-- 108 -->
    <ScalarVariable name="pe_fallback_hz" valueReference="88" description="With pe_accel = auto: the prediction error&apos;s filter corner once it fell back to the rate derivative" causality="parameter" variability="fixed">
      <Real unit="Hz" min="0.001" max="100.0" start="0.5"/>
    </ScalarVariable>
    <!-- 109 -->
    <ScalarVariable name="pe_smooth_hz" valueReference="89" description="While the prediction error&apos;s acceleration is the rate derivative: its filter corner on a smooth road, blended by the roughness schedule toward the rough-road corner (pe_fallback_hz, or pe_filter_hz with pe_accel = rate_derivative); needs sched_r_hi &gt; 0 (0: off)" causality="parameter" variability="fixed">
      <Real unit="Hz" min="0.0" max="100.0" start="2.0"/>
    </ScalarVariable>
    <!-- 110 -->
    <ScalarVariable name="pi_filter_hz" valueReference="90" description="The pi law&apos;s cut-off of the measurement low-pass (0: meas_filter_hz)" causality="parameter" variability="fixed">
      <Real unit="Hz" min="0.0" max="100000.0" start="0.4730032085410999"/>
    </ScalarVariable>
    <!-- 111 -->
    <ScalarVariable name="hmpc_filter_hz" valueReference="91" description="The hmpc law&apos;s cut-off of the measurement low-pass (0: meas_filter_hz)" causality="parameter" variability="fixed">
      <Real unit="Hz" min="0.0" max="100000.0" start="0.283543231882947"/>
    </ScalarVariable>
    <!-- 112 -->
    <ScalarVariable name="wrong_way_band" valueReference="92" description="Wrong-way interlock (every law): the deflating valve stays shut while the feedback&apos;s height is more than this below x_d, the inflating one while more than this above (0: off)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.0" max="0.1" start="0.0031716663502744883"/>
    </ScalarVariable>
    <!-- 113 -->
    <ScalarVariable name="pi_wrong_way_band" valueReference="93" description="The pi law&apos;s wrong-way interlock band (0: wrong_way_band)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.0" max="0.1" start="0.0020290280107085785"/>
    </ScalarVariable>
    <!-- 114 -->
    <ScalarVariable name="hmpc_wrong_way_band" valueReference="94" description="The hmpc law&apos;s wrong-way interlock band (0: wrong_way_band)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.0" max="0.1" start="0.0015319907006968315"/>
    </ScalarVariable>
    <!-- 115 -->
    <ScalarVariable name="ref_lead" valueReference="95" description="Preview: the adaptive law tracks the reference this far ahead (0: off); the x_d outputs stay the reference" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="1.0" start="0.008953615539990984"/>
    </ScalarVariable>
    <!-- 116 -->
    <ScalarVariable name="pi_ref_lead" valueReference="96" description="The pi law&apos;s preview of the reference (0: off; no fallback to ref_lead)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="1.0" start="0.0"/>
    </ScalarVariable>
    <!-- 117 -->
    <ScalarVariable name="hmpc_ref_lead" valueReference="97" description="The hmpc law&apos;s preview of the reference (0: off; no fallback to ref_lead)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" max="1.0" start="0.005061059348895241"/>
    </ScalarVariable>
    <!-- 118 -->
    <ScalarVariable name="hmpc_damping" valueReference="6" description="hmpc body-mode prediction&apos;s damper force: linear (c*x2, controller.md 7) or tanh (the whole tanh model)" causality="parameter" variability="fixed">
      <String start="tanh"/>
    </ScalarVariable>
    <!-- 119 -->
    <ScalarVariable name="network_file" valueReference="7" description="RBF network file, relative to the FMU&apos;s resources/ or absolute; read when set (a missing or malformed file is refused). Shipped: rbf_network.json (the paper&apos;s bench strokes, default) and network_wide.json (strokes over -30 .. +80 mm)" causality="parameter" variability="fixed">
      <String start="rbf_network.json"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="71" dependencies=""/>
      <Unknown index="72" dependencies=""/>
      <Unknown index="73" dependencies=""/>
      <Unknown index="74" dependencies=""/>
      <Unknown index="75" dependencies=""/>
      <Unknown index="76" dependencies=""/>
      <Unknown index="77" dependencies=""/>
      <Unknown index="78" dependencies=""/>
      <Unknown index="79" dependencies=""/>
      <Unknown index="80" dependencies=""/>
      <Unknown index="81" dependencies=""/>
      <Unknown index="82" dependencies=""/>
      <Unknown index="83" dependencies=""/>
      <Unknown index="84" dependencies=""/>
      <Unknown index="85" dependencies=""/>
      <Unknown index="86" dependencies=""/>
      <Unknown index="87" dependencies=""/>
      <Unknown index="88" dependencies=""/>
      <Unknown index="89" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
