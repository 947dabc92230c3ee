<?xml version="1.0" encoding="UTF-8"?>
<!-- A forced merge: 2 through lanes and, on their right, a lane that ends at 600 m (an acceleration lane
     or a lane drop). Nodes on the road's reference (its right edge at the start). -->
<nodes>
    <node id="n0" x="0.00" y="0.00"/>
    <node id="n1" x="600.00" y="0.00"/>
    <node id="n2" x="2000.00" y="0.00"/>
</nodes>
