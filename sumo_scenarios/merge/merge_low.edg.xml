<?xml version="1.0" encoding="UTF-8"?>
<!-- 3.5 m lanes, 60 km/h: "approach" 600 m with 3 lanes (lane 0, the rightmost, ends at its end), "main"
     1400 m with the 2 through lanes. -->
<edges>
    <edge id="approach" from="n0" to="n1" numLanes="3" speed="16.67" width="3.50" priority="1"/>
    <edge id="main" from="n1" to="n2" numLanes="2" speed="16.67" width="3.50" priority="1"/>
</edges>
