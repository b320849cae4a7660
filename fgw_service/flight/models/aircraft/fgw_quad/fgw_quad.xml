<?xml version="1.0"?>
<!--
  fgw_quad: an F450-class quadcopter for fgw-service (docs/flight.md describes it in full).

  Physical figures
    mass 1.4 kg and inertia Ixx = Iyy = 0.019, Izz = 0.0252 kg m^2: those of the F450 model that
      ships with JSBSim (aircraft/F450/Mass.xml).
    rotor hubs at x, y = +-0.1651 m from the centre of gravity (a 467 mm motor-to-motor diagonal,
      the F450 frame; aircraft/F450/Propulsion.xml), thrust along body -z.
    rotor thrust: linear in the command, 0 .. 8.0 N per rotor (fcs/fgw/rotor-max-n), i.e. a
      thrust-to-weight ratio of 2.33 and hover at 43 % of full thrust; first-order motor/rotor
      response with a 30 ms time constant.
    rotor reaction torque: 0.016 N m per N of thrust (a typical torque/thrust ratio of a 9-10 inch
      propeller); front-right and aft-left rotors push the nose one way, the others the other way.
    drag: CD = 1.0 on a reference area of 0.016129 m^2 (the F450 model's figures), along the
      relative wind, so that wind drifts the airframe and speed costs tilt.

  Flight control system (runs in C++ at the JSBSim rate):
    attitude P loop (roll, pitch, heading) -> body-rate PID loops -> torque -> mixer -> rotor
    thrusts, with the collective thrust and the attitude targets set from Python by the position
    controller (fgw_service/flight/controller.py). Inputs, all under fcs/fgw/:
      armed (0 or 1), roll-cmd-rad, pitch-cmd-rad, heading-cmd-rad, thrust-cmd-n.
-->
<fdm_config name="fgw_quad" version="2.0" release="BETA">
  <fileheader>
    <author>fgw-service</author>
    <description>F450-class quadcopter with rotors as external forces and an attitude/rate FCS</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2">0.016129</wingarea>
    <wingspan unit="M">0.467</wingspan>
    <chord unit="M">0.127</chord>
    <location name="AERORP" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="EYEPOINT" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="VRP" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2">0.0190</ixx>
    <iyy unit="KG*M2">0.0190</iyy>
    <izz unit="KG*M2">0.0252</izz>
    <ixy unit="KG*M2">0</ixy>
    <ixz unit="KG*M2">0</ixz>
    <iyz unit="KG*M2">0</iyz>
    <emptywt unit="KG">1.4</emptywt>
    <location name="CG" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </mass_balance>

  <!-- Four skid feet 0.15 m below the centre of gravity (structural frame: x aft, y right, z up). -->
  <ground_reactions>
    <contact type="STRUCTURE" name="foot_fr">
      <location unit="M"><x>-0.12</x><y>0.12</y><z>-0.15</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">800</spring_coeff>
      <damping_coeff unit="N/M/SEC">40</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="foot_fl">
      <location unit="M"><x>-0.12</x><y>-0.12</y><z>-0.15</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">800</spring_coeff>
      <damping_coeff unit="N/M/SEC">40</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="foot_ar">
      <location unit="M"><x>0.12</x><y>0.12</y><z>-0.15</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">800</spring_coeff>
      <damping_coeff unit="N/M/SEC">40</damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="foot_al">
      <location unit="M"><x>0.12</x><y>-0.12</y><z>-0.15</z></location>
      <static_friction>0.8</static_friction>
      <dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">800</spring_coeff>
      <damping_coeff unit="N/M/SEC">40</damping_coeff>
    </contact>
  </ground_reactions>

  <propulsion/>

  <system name="fgw-fcs">
    <!-- Inputs written by the Python position controller. -->
    <property value="0">fcs/fgw/armed</property>
    <property value="0">fcs/fgw/roll-cmd-rad</property>
    <property value="0">fcs/fgw/pitch-cmd-rad</property>
    <property value="0">fcs/fgw/heading-cmd-rad</property>
    <property value="0">fcs/fgw/thrust-cmd-n</property>
    <!-- Tunables (docs/flight.md, "Gains"). -->
    <property value="6.0">fcs/fgw/att-kp</property>
    <property value="3.0">fcs/fgw/heading-kp</property>
    <property value="4.0">fcs/fgw/rate-max-rps</property>
    <property value="1.5">fcs/fgw/yaw-rate-max-rps</property>
    <property value="8.0">fcs/fgw/rotor-max-n</property>
    <property value="0.016">fcs/fgw/torque-per-thrust-m</property>
    <property value="0.1651">fcs/fgw/arm-m</property>

    <channel name="attitude">
      <!-- -1 while disarmed: the PID trigger then resets its integrator. -->
      <fcs_function name="fcs/fgw/pid-trigger">
        <function><difference><property>fcs/fgw/armed</property><value>1</value></difference></function>
      </fcs_function>

      <fcs_function name="fcs/fgw/p-cmd-rps">
        <function>
          <product>
            <property>fcs/fgw/att-kp</property>
            <difference>
              <property>fcs/fgw/roll-cmd-rad</property>
              <property>attitude/phi-rad</property>
            </difference>
          </product>
        </function>
        <clipto><min>-fcs/fgw/rate-max-rps</min><max>fcs/fgw/rate-max-rps</max></clipto>
      </fcs_function>

      <fcs_function name="fcs/fgw/q-cmd-rps">
        <function>
          <product>
            <property>fcs/fgw/att-kp</property>
            <difference>
              <property>fcs/fgw/pitch-cmd-rad</property>
              <property>attitude/theta-rad</property>
            </difference>
          </product>
        </function>
        <clipto><min>-fcs/fgw/rate-max-rps</min><max>fcs/fgw/rate-max-rps</max></clipto>
      </fcs_function>

      <!-- Heading error wrapped to (-pi, pi] with atan2(sin e, cos e). -->
      <fcs_function name="fcs/fgw/r-cmd-rps">
        <function>
          <product>
            <property>fcs/fgw/heading-kp</property>
            <atan2>
              <sin><difference><property>fcs/fgw/heading-cmd-rad</property><property>attitude/psi-rad</property></difference></sin>
              <cos><difference><property>fcs/fgw/heading-cmd-rad</property><property>attitude/psi-rad</property></difference></cos>
            </atan2>
          </product>
        </function>
        <clipto><min>-fcs/fgw/yaw-rate-max-rps</min><max>fcs/fgw/yaw-rate-max-rps</max></clipto>
      </fcs_function>
    </channel>

    <channel name="rates">
      <summer name="fcs/fgw/p-err-rps">
        <input>fcs/fgw/p-cmd-rps</input>
        <input>-velocities/p-rad_sec</input>
      </summer>
      <pid name="fcs/fgw/p-accel-cmd">
        <input>fcs/fgw/p-err-rps</input>
        <kp>25.0</kp>
        <ki>10.0</ki>
        <kd>0.25</kd>
        <trigger>fcs/fgw/pid-trigger</trigger>
      </pid>
      <summer name="fcs/fgw/q-err-rps">
        <input>fcs/fgw/q-cmd-rps</input>
        <input>-velocities/q-rad_sec</input>
      </summer>
      <pid name="fcs/fgw/q-accel-cmd">
        <input>fcs/fgw/q-err-rps</input>
        <kp>25.0</kp>
        <ki>10.0</ki>
        <kd>0.25</kd>
        <trigger>fcs/fgw/pid-trigger</trigger>
      </pid>
      <summer name="fcs/fgw/r-err-rps">
        <input>fcs/fgw/r-cmd-rps</input>
        <input>-velocities/r-rad_sec</input>
      </summer>
      <pid name="fcs/fgw/r-accel-cmd">
        <input>fcs/fgw/r-err-rps</input>
        <kp>8.0</kp>
        <ki>2.0</ki>
        <kd>0.0</kd>
        <trigger>fcs/fgw/pid-trigger</trigger>
      </pid>
    </channel>

    <channel name="mixer">
      <!-- Torques (N m) = inertia x commanded angular acceleration. -->
      <pure_gain name="fcs/fgw/roll-torque-nm"><input>fcs/fgw/p-accel-cmd</input><gain>0.0190</gain></pure_gain>
      <pure_gain name="fcs/fgw/pitch-torque-nm"><input>fcs/fgw/q-accel-cmd</input><gain>0.0190</gain></pure_gain>
      <pure_gain name="fcs/fgw/yaw-torque-nm"><input>fcs/fgw/r-accel-cmd</input><gain>0.0252</gain></pure_gain>

      <!-- Per-rotor shares: roll L = d (-T_fr + T_al + T_fl - T_ar), pitch M = d (T_fr - T_al +
           T_fl - T_ar), yaw N = k (T_fr + T_al - T_fl - T_ar); solved for the four thrusts. -->
      <fcs_function name="fcs/fgw/roll-share-n">
        <function><quotient><property>fcs/fgw/roll-torque-nm</property><product><value>4</value><property>fcs/fgw/arm-m</property></product></quotient></function>
      </fcs_function>
      <fcs_function name="fcs/fgw/pitch-share-n">
        <function><quotient><property>fcs/fgw/pitch-torque-nm</property><product><value>4</value><property>fcs/fgw/arm-m</property></product></quotient></function>
      </fcs_function>
      <fcs_function name="fcs/fgw/yaw-share-n">
        <function><quotient><property>fcs/fgw/yaw-torque-nm</property><product><value>4</value><property>fcs/fgw/torque-per-thrust-m</property></product></quotient></function>
      </fcs_function>
      <fcs_function name="fcs/fgw/collective-share-n">
        <function><product><value>0.25</value><property>fcs/fgw/thrust-cmd-n</property></product></function>
      </fcs_function>

      <fcs_function name="fcs/fgw/fr-cmd-n">
        <function><product><property>fcs/fgw/armed</property><sum>
          <property>fcs/fgw/collective-share-n</property>
          <product><value>-1</value><property>fcs/fgw/roll-share-n</property></product>
          <property>fcs/fgw/pitch-share-n</property>
          <property>fcs/fgw/yaw-share-n</property>
        </sum></product></function>
        <clipto><min>0</min><max>fcs/fgw/rotor-max-n</max></clipto>
      </fcs_function>
      <fcs_function name="fcs/fgw/al-cmd-n">
        <function><product><property>fcs/fgw/armed</property><sum>
          <property>fcs/fgw/collective-share-n</property>
          <property>fcs/fgw/roll-share-n</property>
          <product><value>-1</value><property>fcs/fgw/pitch-share-n</property></product>
          <property>fcs/fgw/yaw-share-n</property>
        </sum></product></function>
        <clipto><min>0</min><max>fcs/fgw/rotor-max-n</max></clipto>
      </fcs_function>
      <fcs_function name="fcs/fgw/fl-cmd-n">
        <function><product><property>fcs/fgw/armed</property><sum>
          <property>fcs/fgw/collective-share-n</property>
          <property>fcs/fgw/roll-share-n</property>
          <property>fcs/fgw/pitch-share-n</property>
          <product><value>-1</value><property>fcs/fgw/yaw-share-n</property></product>
        </sum></product></function>
        <clipto><min>0</min><max>fcs/fgw/rotor-max-n</max></clipto>
      </fcs_function>
      <fcs_function name="fcs/fgw/ar-cmd-n">
        <function><product><property>fcs/fgw/armed</property><sum>
          <property>fcs/fgw/collective-share-n</property>
          <product><value>-1</value><property>fcs/fgw/roll-share-n</property></product>
          <product><value>-1</value><property>fcs/fgw/pitch-share-n</property></product>
          <product><value>-1</value><property>fcs/fgw/yaw-share-n</property></product>
        </sum></product></function>
        <clipto><min>0</min><max>fcs/fgw/rotor-max-n</max></clipto>
      </fcs_function>
    </channel>

    <channel name="rotors">
      <!-- Motor and rotor spin-up: first order, 30 ms (c1 = 1 / 0.03 s). -->
      <lag_filter name="fcs/fgw/fr-thrust-n"><input>fcs/fgw/fr-cmd-n</input><c1>33.3</c1></lag_filter>
      <lag_filter name="fcs/fgw/al-thrust-n"><input>fcs/fgw/al-cmd-n</input><c1>33.3</c1></lag_filter>
      <lag_filter name="fcs/fgw/fl-thrust-n"><input>fcs/fgw/fl-cmd-n</input><c1>33.3</c1></lag_filter>
      <lag_filter name="fcs/fgw/ar-thrust-n"><input>fcs/fgw/ar-cmd-n</input><c1>33.3</c1></lag_filter>
      <fcs_function name="fcs/fgw/reaction-torque-nm">
        <function><product><property>fcs/fgw/torque-per-thrust-m</property><sum>
          <property>fcs/fgw/fr-thrust-n</property>
          <property>fcs/fgw/al-thrust-n</property>
          <product><value>-1</value><property>fcs/fgw/fl-thrust-n</property></product>
          <product><value>-1</value><property>fcs/fgw/ar-thrust-n</property></product>
        </sum></product></function>
      </fcs_function>
    </channel>
  </system>

  <!-- Rotor thrusts as body-frame forces at the hubs; JSBSim wants pounds (1 N = 0.224809 lbf). -->
  <external_reactions>
    <force name="rotor_fr" frame="BODY">
      <function><product><property>fcs/fgw/fr-thrust-n</property><value>0.224809</value></product></function>
      <location unit="M"><x>-0.1651</x><y>0.1651</y><z>0.025</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <force name="rotor_al" frame="BODY">
      <function><product><property>fcs/fgw/al-thrust-n</property><value>0.224809</value></product></function>
      <location unit="M"><x>0.1651</x><y>-0.1651</y><z>0.025</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <force name="rotor_fl" frame="BODY">
      <function><product><property>fcs/fgw/fl-thrust-n</property><value>0.224809</value></product></function>
      <location unit="M"><x>-0.1651</x><y>-0.1651</y><z>0.025</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <force name="rotor_ar" frame="BODY">
      <function><product><property>fcs/fgw/ar-thrust-n</property><value>0.224809</value></product></function>
      <location unit="M"><x>0.1651</x><y>0.1651</y><z>0.025</z></location>
      <direction><x>0</x><y>0</y><z>-1</z></direction>
    </force>
    <!-- Rotor reaction torque about body z (1 N m = 0.737562 lbf ft). -->
    <moment name="rotor_torque" frame="BODY">
      <function><product><property>fcs/fgw/reaction-torque-nm</property><value>0.737562</value></product></function>
      <direction><x>0</x><y>0</y><z>1</z></direction>
    </moment>
  </external_reactions>

  <aerodynamics>
    <axis name="DRAG">
      <function name="aero/force/fgw-drag">
        <description>Drag along the relative wind: qbar * S * CD, CD = 1.0</description>
        <product><property>aero/qbar-area</property><value>1.0</value></product>
      </function>
    </axis>
    <!-- No aerodynamic moments: the rate loops see the bare inertia. Declaring the axis names
         the moment axis system (body) so JSBSim does not print a notice at load. -->
    <axis name="ROLL">
      <function name="aero/moment/fgw-roll">
        <value>0</value>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
