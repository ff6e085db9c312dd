<nodes>
  <node id="p0" x="0.00" y="0.00" type="priority" />
  <node id="p1" x="630000.00" y="0.00" type="priority" />
  <node id="p2" x="630300.00" y="0.00" type="priority" />
  <node id="p3" x="700010.00" y="0.00" type="priority" />
</nodes>
