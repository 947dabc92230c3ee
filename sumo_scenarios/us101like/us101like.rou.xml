<?xml version="1.0" encoding="UTF-8"?>
<!-- Route and vehicle types of the lane-exchange encounter. iaplan inserts the vehicles itself (AV, HDV,
     background) on the route named "main" (config key scenario.route_id); the types' driver parameters are
     defaults that each episode randomises. -->
<routes>
    <vType id="hdv" vClass="passenger" carFollowModel="Krauss" laneChangeModel="LC2013" length="4.5" width="1.8"
           accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.5" tau="1.0" minGap="2.5" speedFactor="1.0"/>
    <vType id="bg" vClass="passenger" carFollowModel="Krauss" laneChangeModel="LC2013" length="4.5" width="1.8"
           accel="2.6" decel="4.5" emergencyDecel="9.0" sigma="0.5" tau="1.0" minGap="2.5" speedFactor="normc(1,0.1,0.8,1.2)"
           color="0.6,0.6,0.6"/>
    <vType id="av" vClass="passenger" length="4.5" width="1.8" accel="3.0" decel="6.0" emergencyDecel="9.0"
           sigma="0.0" minGap="2.0" color="1,0,0"/>
    <route id="main" edges="freeway"/>
</routes>
