<?xml version="1.0" encoding="UTF-8"?>
<!-- 3.5 m lanes, 108 km/h; 3 lanes, 4 lanes (added on the right), 3 lanes: the lane count changes along the route. -->
<edges>
    <edge id="approach" from="n0" to="n1" numLanes="3" speed="30.00" width="3.50" priority="1"/>
    <edge id="auxiliary" from="n1" to="n2" numLanes="4" speed="30.00" width="3.50" priority="1"/>
    <edge id="exit" from="n2" to="n3" numLanes="3" speed="30.00" width="3.50" priority="1"/>
</edges>
