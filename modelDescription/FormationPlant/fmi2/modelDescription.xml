<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FormationPlant" guid="{b94fedb3-5e6f-4a3d-521b-05c9771af0fa}" description="Chief and charged deputy in Earth orbit (ECI): two-body + J2 gravity, geomagnetic Lorentz force on the deputy (tilted dipole co-rotating with the Earth), impulsive delta-v" author="The lorentz_formation contributors" version="0.1.0" copyright="Copyright (c) 2026 The lorentz_formation contributors" license="MIT OR Apache-2.0" generationTool="lorentz_formation 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="FormationPlant" completedIntegratorStepNotNeeded="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <CoSimulation modelIdentifier="FormationPlant" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="C/kg"><BaseUnit kg="-1" s="1" A="1"/></Unit>
    <Unit name="T"><BaseUnit kg="1" s="-2" A="-1"/></Unit>
    <Unit name="d"><BaseUnit s="1" factor="86400"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m3/s2"><BaseUnit m="3" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, impulses and other events"/>
    <Category name="logStatusWarning" description="Messages with status Warning"/>
    <Category name="logStatusDiscard" description="Messages with status Discard"/>
    <Category name="logStatusError" description="Messages with status Error"/>
    <Category name="logStatusFatal" description="Messages with status Fatal"/>
    <Category name="logAll" description="All messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="5944.0" stepSize="1.0"/>
  <ModelVariables>
    <ScalarVariable name="chief_a" valueReference="0" description="Chief initial semimajor axis" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="7092000.0"/>
    </ScalarVariable>
    <ScalarVariable name="chief_e" valueReference="1" description="Chief initial eccentricity (0 &lt;= e &lt; 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" max="0.9999999999999999" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="chief_i" valueReference="2" description="Chief initial inclination" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="0.0" max="3.141592653589793" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="chief_raan" valueReference="3" description="Chief initial right ascension of the ascending node" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="chief_argp" valueReference="4" description="Chief initial argument of perigee" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="chief_M0" valueReference="5" description="Chief mean anomaly at the start time (0: the run starts at perigee passage)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="6" description="Earth gravitational parameter mu (eq. 6)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m3/s2" start="398600000000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="R_e" valueReference="7" description="Earth equatorial radius R_e: J2 reference radius (eq. 8) and the surface of the perigee check" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="6378000.0"/>
    </ScalarVariable>
    <ScalarVariable name="J2" valueReference="8" description="Second zonal harmonic J2 of the Earth's gravity (eq. 8; in the controller: the secular drift of the nominal orbit of each receding-horizon window, and formulation 1's mean-element map and drift)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.001083"/>
    </ScalarVariable>
    <ScalarVariable name="omega_E" valueReference="9" description="Earth rotation rate (field co-rotation and v_rel = v - omega_E x r)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="7.2921159e-5"/>
    </ScalarVariable>
    <ScalarVariable name="B0" valueReference="10" description="Dipole field strength at the magnetic equator on the reference sphere (default DGRF 1975: 30696 nT)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="T" start="3.0696e-5"/>
    </ScalarVariable>
    <ScalarVariable name="R_B" valueReference="11" description="Reference radius of the dipole field (IGRF: 6371.2 km)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="6371200.0"/>
    </ScalarVariable>
    <ScalarVariable name="dipole_coelevation" valueReference="12" description="Coelevation of the dipole axis (southern-pointing, direction of g11, h11, g10) in the Earth-fixed frame (DGRF 1975: 168.7 deg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="2.9443704481144337"/>
    </ScalarVariable>
    <ScalarVariable name="dipole_longitude" valueReference="13" description="East longitude of the dipole axis in the Earth-fixed frame (DGRF 1975: 109.5 deg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="1.911135530933791"/>
    </ScalarVariable>
    <ScalarVariable name="greenwich_angle0" valueReference="14" description="Greenwich sidereal angle at t = 0 (without start_epoch_jd: the Earth-fixed frame turns by greenwich_angle0 + omega_E t)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="start_epoch_jd" valueReference="15" description="Absolute epoch of t = 0 as a Julian date in UTC (0 = none, the default), carried as a Real because the variable table has no String type (an f64 Julian date resolves about 40 us). When set: the Earth rotation angle is the IAU 2000 ERA of the epoch + t (IERS Conventions 2010 eq. 5.15, UT1 = UTC) instead of greenwich_angle0 + omega_E t (so greenwich_angle0 must stay 0), and IGRF-14 takes the Gauss coefficients of the epoch's decimal year, evaluated once at initialization (the secular variation over the run is neglected); plant: field_model = 1 needs it; controller: used only with field_from_igrf. Must lie in 1900.0-2030.0 (JD 2415020.5-2462502.5), the validity of IGRF-14" causality="parameter" variability="fixed" initial="exact">
      <Real unit="d" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="deputy_rho0_x" valueReference="16" description="Deputy initial position relative to the chief in the chief's Hill frame (x radial, y along-track, z orbit normal), x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="deputy_rho0_y" valueReference="17" description="Deputy initial position relative to the chief in the chief's Hill frame (x radial, y along-track, z orbit normal), y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="deputy_rho0_z" valueReference="18" description="Deputy initial position relative to the chief in the chief's Hill frame (x radial, y along-track, z orbit normal), z component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1818.181818181818"/>
    </ScalarVariable>
    <ScalarVariable name="deputy_rhodot0_x" valueReference="19" description="Deputy initial velocity relative to the chief, Hill frame (d/dt of deputy_rho0, eq. 5b), x component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="deputy_rhodot0_y" valueReference="20" description="Deputy initial velocity relative to the chief, Hill frame (d/dt of deputy_rho0, eq. 5b), y component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="-2.4789898282681544"/>
    </ScalarVariable>
    <ScalarVariable name="deputy_rhodot0_z" valueReference="21" description="Deputy initial velocity relative to the chief, Hill frame (d/dt of deputy_rho0, eq. 5b), z component" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="chief_mean_elements" valueReference="22" description="The chief_* elements are Brouwer mean elements (first order, Schaub &amp; Junkins App. F), converted to osculating at initialization" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="enable_J2" valueReference="23" description="Include the J2 perturbation on chief and deputy" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="enable_lorentz" valueReference="24" description="Include the Lorentz force on the charged deputy" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="field_model" valueReference="25" description="Geomagnetic field of the Lorentz force (eq. 9a) and of B_*: 0 = tilted dipole co-rotating with the Earth (B0, R_B, dipole_coelevation, dipole_longitude; the papers' model), 1 = IGRF-14 of IAGA V-MOD (degree igrf_degree, coefficients of the decimal year at start_epoch_jd, which it needs)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="igrf_degree" valueReference="26" description="Truncation degree N of IGRF-14 (field_model = 1): 1..=13, 13 = the full main field, 1 = the centred dipole (g10, g11, h11) of the epoch" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="13" start="13"/>
    </ScalarVariable>
    <ScalarVariable name="igrf_midpoint_reuse" valueReference="27" description="Cached IGRF-14 evaluation (field_model = 1, integrator = 0): RK4's second midpoint stage takes the field of its first, the two points a h^2/4 (about 2 cm at 0.1 s) apart; relative field error below 1e-8, a quarter fewer field evaluations" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="integrator" valueReference="28" description="Integration method: 0 = fixed-step RK4 (step rk4_step), 1 = adaptive DOP853 (rel_tol, abs_tol)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="rk4_step" valueReference="29" description="Maximum RK4 step; each communication step is cut into equal substeps no longer than this" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="rel_tol" valueReference="30" description="DOP853 relative tolerance" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1e-12"/>
    </ScalarVariable>
    <ScalarVariable name="abs_tol" valueReference="31" description="DOP853 absolute tolerance (applies to m and m/s state components)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1e-6"/>
    </ScalarVariable>
    <ScalarVariable name="q_m" valueReference="32" description="Deputy specific charge q/m, held constant over the communication step (the charge acting is charge_scale q_m)" causality="input" variability="continuous">
      <Real unit="C/kg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dv_x" valueReference="33" description="Impulse delta-v in the chief's Hill frame, applied (times impulse_scale) once when impulse_count changes: at the start of the next step (co-simulation) or at the event (event mode, Model Exchange), x component" causality="input" variability="discrete">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dv_y" valueReference="34" description="Impulse delta-v in the chief's Hill frame, applied (times impulse_scale) once when impulse_count changes: at the start of the next step (co-simulation) or at the event (event mode, Model Exchange), y component" causality="input" variability="discrete">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="dv_z" valueReference="35" description="Impulse delta-v in the chief's Hill frame, applied (times impulse_scale) once when impulse_count changes: at the start of the next step (co-simulation) or at the event (event mode, Model Exchange), z component" causality="input" variability="discrete">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="impulse_count" valueReference="36" description="Impulse counter: when it differs from its value at the last applied impulse (0 before the first), dv is applied once, at the start of the next step (co-simulation) or in event mode (fmi2NewDiscreteStates / fmi3UpdateDiscreteStates)" causality="input" variability="discrete">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="rho_x" valueReference="37" description="Deputy position relative to the chief, Hill frame (eq. 5a), x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="rho_y" valueReference="38" description="Deputy position relative to the chief, Hill frame (eq. 5a), y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="rho_z" valueReference="39" description="Deputy position relative to the chief, Hill frame (eq. 5a), z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_x" valueReference="40" description="Deputy velocity relative to the chief, Hill frame (eq. 5b), x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_y" valueReference="41" description="Deputy velocity relative to the chief, Hill frame (eq. 5b), y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_z" valueReference="42" description="Deputy velocity relative to the chief, Hill frame (eq. 5b), z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="r_c_x" valueReference="43" description="Chief position, ECI (continuous state), x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" nominal="7000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_c_y" valueReference="44" description="Chief position, ECI (continuous state), y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" nominal="7000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_c_z" valueReference="45" description="Chief position, ECI (continuous state), z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" nominal="7000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_c_x" valueReference="46" description="Chief velocity, ECI (continuous state), x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" nominal="7500.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_c_y" valueReference="47" description="Chief velocity, ECI (continuous state), y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" nominal="7500.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_c_z" valueReference="48" description="Chief velocity, ECI (continuous state), z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" nominal="7500.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_d_x" valueReference="49" description="Deputy position, ECI, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="r_d_y" valueReference="50" description="Deputy position, ECI, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="r_d_z" valueReference="51" description="Deputy position, ECI, z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="v_d_x" valueReference="52" description="Deputy velocity, ECI, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="v_d_y" valueReference="53" description="Deputy velocity, ECI, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="v_d_z" valueReference="54" description="Deputy velocity, ECI, z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="chief_osc_a" valueReference="55" description="Chief osculating semimajor axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="chief_osc_e" valueReference="56" description="Chief osculating eccentricity" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="chief_osc_i" valueReference="57" description="Chief osculating inclination" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="chief_osc_raan" valueReference="58" description="Chief osculating right ascension of the ascending node (0 for an equatorial orbit)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="chief_osc_argp" valueReference="59" description="Chief osculating argument of perigee (from the ECI 1-axis for an equatorial orbit)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="chief_true_anomaly" valueReference="60" description="Chief osculating true anomaly" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="B_x" valueReference="61" description="Geomagnetic field at the deputy, ECI (the model of field_model), x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="T"/>
    </ScalarVariable>
    <ScalarVariable name="B_y" valueReference="62" description="Geomagnetic field at the deputy, ECI (the model of field_model), y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="T"/>
    </ScalarVariable>
    <ScalarVariable name="B_z" valueReference="63" description="Geomagnetic field at the deputy, ECI (the model of field_model), z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="T"/>
    </ScalarVariable>
    <ScalarVariable name="f_L_x" valueReference="64" description="Lorentz acceleration on the deputy for the current effective specific charge charge_scale q_m, ECI, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="f_L_y" valueReference="65" description="Lorentz acceleration on the deputy for the current effective specific charge charge_scale q_m, ECI, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="f_L_z" valueReference="66" description="Lorentz acceleration on the deputy for the current effective specific charge charge_scale q_m, ECI, z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="dv_total" valueReference="67" description="Sum of the magnitudes of the impulses applied so far (each impulse_scale times the commanded dv)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="impulses_applied" valueReference="68" description="Number of impulses applied so far" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="altitude_chief" valueReference="69" description="Chief distance above the sphere of radius R_e, |r_c| - R_e (event indicator: impact at 0)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="altitude_deputy" valueReference="70" description="Deputy distance above the sphere of radius R_e, |r_d| - R_e (event indicator: impact at 0)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="rho_eci_x" valueReference="71" description="Deputy position relative to the chief, ECI (continuous state, eq. 7), x component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m" nominal="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="rho_eci_y" valueReference="72" description="Deputy position relative to the chief, ECI (continuous state, eq. 7), y component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m" nominal="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="rho_eci_z" valueReference="73" description="Deputy position relative to the chief, ECI (continuous state, eq. 7), z component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m" nominal="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_eci_x" valueReference="74" description="Deputy velocity relative to the chief, ECI (continuous state), x component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" nominal="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_eci_y" valueReference="75" description="Deputy velocity relative to the chief, ECI (continuous state), y component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" nominal="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_eci_z" valueReference="76" description="Deputy velocity relative to the chief, ECI (continuous state), z component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" nominal="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="der(r_c)_x" valueReference="77" description="Time derivative of r_c (eq. 6a), x component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="44"/>
    </ScalarVariable>
    <ScalarVariable name="der(r_c)_y" valueReference="78" description="Time derivative of r_c (eq. 6a), y component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="45"/>
    </ScalarVariable>
    <ScalarVariable name="der(r_c)_z" valueReference="79" description="Time derivative of r_c (eq. 6a), z component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="46"/>
    </ScalarVariable>
    <ScalarVariable name="der(v_c)_x" valueReference="80" description="Time derivative of v_c: gravity with J2 (eq. 6a, 8), x component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="47"/>
    </ScalarVariable>
    <ScalarVariable name="der(v_c)_y" valueReference="81" description="Time derivative of v_c: gravity with J2 (eq. 6a, 8), y component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="48"/>
    </ScalarVariable>
    <ScalarVariable name="der(v_c)_z" valueReference="82" description="Time derivative of v_c: gravity with J2 (eq. 6a, 8), z component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="49"/>
    </ScalarVariable>
    <ScalarVariable name="der(rho_eci)_x" valueReference="83" description="Time derivative of rho_eci (eq. 7), x component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="72"/>
    </ScalarVariable>
    <ScalarVariable name="der(rho_eci)_y" valueReference="84" description="Time derivative of rho_eci (eq. 7), y component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="73"/>
    </ScalarVariable>
    <ScalarVariable name="der(rho_eci)_z" valueReference="85" description="Time derivative of rho_eci (eq. 7), z component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="74"/>
    </ScalarVariable>
    <ScalarVariable name="der(rhodot_eci)_x" valueReference="86" description="Time derivative of rhodot_eci: differential gravity and the Lorentz force (eq. 7, 9a), x component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="75"/>
    </ScalarVariable>
    <ScalarVariable name="der(rhodot_eci)_y" valueReference="87" description="Time derivative of rhodot_eci: differential gravity and the Lorentz force (eq. 7, 9a), y component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="76"/>
    </ScalarVariable>
    <ScalarVariable name="der(rhodot_eci)_z" valueReference="88" description="Time derivative of rhodot_eci: differential gravity and the Lorentz force (eq. 7, 9a), z component" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="77"/>
    </ScalarVariable>
    <ScalarVariable name="impulse_scale" valueReference="89" description="Thruster magnitude error (Monte Carlo dispersions): the applied impulse is impulse_scale times the commanded dv (0 &lt; impulse_scale &lt;= 10; 1 = exact)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" max="10.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="charge_scale" valueReference="90" description="Charge-control error (Monte Carlo dispersions): the specific charge acting in the Lorentz force (eq. 9a; f_L_*, der(rhodot_eci_*)) is charge_scale times the commanded q_m (0 &lt; charge_scale &lt;= 10; 1 = exact)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" max="10.0" start="1.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="38" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="39" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="40" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="41" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="42" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="43" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="44" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="45" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="46" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="47" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="48" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="49" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="50" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="51" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="52" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="53" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="54" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="55" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="56" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="57" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="58" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="59" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="60" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="61" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="62" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="63" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="64" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="65" dependencies="33 44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="66" dependencies="33 44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="67" dependencies="33 44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="68" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="69" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="70" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="71" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
    </Outputs>
    <Derivatives>
      <Unknown index="78" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="79" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="80" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="81" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="82" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="83" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="84" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="85" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="86" dependencies="44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="87" dependencies="33 44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="88" dependencies="33 44 45 46 47 48 49 72 73 74 75 76 77"/>
      <Unknown index="89" dependencies="33 44 45 46 47 48 49 72 73 74 75 76 77"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="38" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="39" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="40" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="41" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="42" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="43" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="44" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="45" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="46" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="47" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="48" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="49" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="50" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="51" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="52" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="53" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="54" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="55" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="56" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="57" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="58" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="59" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="60" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="61" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="62" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="63" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="64" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="65" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 90 91"/>
      <Unknown index="66" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 90 91"/>
      <Unknown index="67" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 90 91"/>
      <Unknown index="68" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="69" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="70" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="71" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="72" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="73" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="74" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="75" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="76" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="77" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="78" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="79" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="80" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="81" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="82" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="83" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="84" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="85" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="86" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 90 91"/>
      <Unknown index="87" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 90 91"/>
      <Unknown index="88" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 90 91"/>
      <Unknown index="89" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 90 91"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
