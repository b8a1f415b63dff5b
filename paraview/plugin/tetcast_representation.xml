<ServerManagerConfiguration>
  <ProxyGroup name="representations">
    <!-- ParaView's unstructured-grid volume representation (ordered
         compositing, k-d tree redistribution, the volume property) with
         tetcast's mapper. -->
    <RepresentationProxy name="TetcastVolumeRepresentation"
                         class="vtkTetcastVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         si_class="vtkSIUnstructuredGridVolumeRepresentationProxy"
                         base_proxygroup="representations"
                         base_proxyname="UnstructuredGridVolumeRepresentation">
      <Documentation>Volume rendering with the tetcast ray caster: each rank
      renders its piece, ParaView composites the pieces in visibility
      order.</Documentation>
      <!-- Any data set, not only unstructured grids (the base's domain). -->
      <InputProperty command="SetInputConnection"
                     name="Input"
                     override="1">
        <DataTypeDomain composite_data_supported="1"
                        name="input_type">
          <DataType value="vtkDataSet" />
        </DataTypeDomain>
        <InputArrayDomain name="input_array_any">
        </InputArrayDomain>
        <Documentation>The data set to render.</Documentation>
      </InputProperty>
      <IntVectorProperty command="SetOpacityPerUnitLength"
                         default_values="0"
                         name="TetcastOpacityPerUnitLength"
                         label="Opacity Per Unit Length"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>Off (the default): the scalar opacity is an
        attenuation per unit distance, as in ParaView's Volume on
        unstructured grids (Projected tetra, Bunyk ray cast, Z sweep). On:
        it is the opacity reached over one unit distance, as in the GPU ray
        caster of image data.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetBlendMode"
                         default_values="0"
                         name="TetcastBlendMode"
                         label="Blend Mode"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry text="Composite" value="0" />
          <Entry text="Maximum Intensity" value="1" />
          <Entry text="Minimum Intensity" value="2" />
          <Entry text="Average Intensity" value="3" />
          <Entry text="Additive" value="4" />
          <Entry text="Isosurface" value="5" />
        </EnumerationDomain>
        <Documentation>How a ray's samples make its pixel, as
        vtkVolumeMapper's blend modes: composite (emission and absorption),
        the scalar's maximum, minimum or length-weighted average along the
        ray (coloured by the colour map, its opacity from the opacity
        map), emission summed without occlusion (additive), or the
        volume property's isosurface values, opaque (isosurface).</Documentation>
      </IntVectorProperty>
      <!-- Shading: "Shade" is the name of ParaView's image Volume
           representation's checkbox; the coefficients keep tetcast names,
           as the surface representations' Ambient, Diffuse, Specular and
           SpecularPower already take those in the outer proxy. Defaults
           are vtkVolumeProperty's. -->
      <IntVectorProperty command="SetShade"
                         default_values="0"
                         name="Shade"
                         label="Shade"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>Light the volume (and the isosurfaces): Blinn-Phong
        with the renderer's headlight (or its first scene light), normals
        from the gradient of the scalar. Point data only: cell data is drawn
        unshaded.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetAmbient"
                            default_values="0"
                            name="TetcastAmbient"
                            label="Ambient"
                            number_of_elements="1">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Ambient coefficient of the shading.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetDiffuse"
                            default_values="1"
                            name="TetcastDiffuse"
                            label="Diffuse"
                            number_of_elements="1">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Diffuse coefficient of the shading.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetSpecular"
                            default_values="0"
                            name="TetcastSpecular"
                            label="Specular"
                            number_of_elements="1">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Specular coefficient of the shading.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetSpecularPower"
                            default_values="10"
                            name="TetcastSpecularPower"
                            label="Specular Power"
                            number_of_elements="1">
        <DoubleRangeDomain name="range" min="0" max="128" />
        <Documentation>Specular exponent of the shading.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetSmoothNormals"
                         default_values="0"
                         name="TetcastSmoothNormals"
                         label="Smooth Normals"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>Normals of the shading: the points' volume-weighted
        mean gradients interpolated in each tet (on), or each tet's
        own gradient (off, the default).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetIsosurfaceValue"
                            set_number_command="SetNumberOfIsosurfaces"
                            name="TetcastIsosurfaceValues"
                            label="Isosurfaces"
                            number_of_elements="0"
                            number_of_elements_per_command="1"
                            repeat_command="1"
                            use_index="1">
        <Documentation>The values of the Isosurface blend mode (at most
        16), in the colour map's colours, each found exactly in every tet;
        with Isosurfaces In Volume, drawn inside the Composite volume too.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetIsosurfacesWithVolume"
                         default_values="0"
                         name="TetcastIsosurfacesWithVolume"
                         label="Isosurfaces In Volume"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>Draw the Isosurfaces inside the Composite volume,
        composited with it in depth order (off: only the Isosurface blend
        mode draws them).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetIsosurfaceOpacity"
                            default_values="1"
                            name="TetcastIsosurfaceOpacity"
                            label="Isosurface Opacity"
                            number_of_elements="1">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Opacity of the isosurfaces (1: opaque).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetNumberOfThreads"
                         default_values="0"
                         name="TetcastThreads"
                         label="Threads"
                         number_of_elements="1">
        <IntRangeDomain name="range" min="0" />
        <Documentation>Threads of the ray caster on each rank; 0 uses all
        cores.</Documentation>
      </IntVectorProperty>
    </RepresentationProxy>

    <Extension name="UnstructuredGridRepresentation">
      <Documentation>Adds the tetcast volume representation (unstructured grids).</Documentation>
      <RepresentationType subproxy="TetcastVolumeRepresentation"
                          text="tetcast volume" />
      <SubProxy>
        <Proxy name="TetcastVolumeRepresentation"
               proxygroup="representations"
               proxyname="TetcastVolumeRepresentation" />
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="tetcast">
            <!-- The unit distance is shared with the Volume
                 representation's; exposed here under its own name so the
                 tetcast panel shows it too. -->
            <Property name="ScalarOpacityUnitDistance"
                      exposed_name="TetcastScalarOpacityUnitDistance" />
            <Property name="TetcastOpacityPerUnitLength" />
            <Property name="TetcastBlendMode" />
            <Property name="TetcastIsosurfaceValues" />
            <Property name="TetcastIsosurfacesWithVolume" />
            <Property name="TetcastIsosurfaceOpacity" />
            <Property name="Shade" />
            <Property name="TetcastAmbient" />
            <Property name="TetcastDiffuse" />
            <Property name="TetcastSpecular" />
            <Property name="TetcastSpecularPower" />
            <Property name="TetcastSmoothNormals" panel_visibility="advanced" />
            <Property name="TetcastThreads" panel_visibility="advanced" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="tetcast volume" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>

    <Extension name="StructuredGridRepresentation">
      <Documentation>Adds the tetcast volume representation (curvilinear structured grids).</Documentation>
      <RepresentationType subproxy="TetcastVolumeRepresentation"
                          text="tetcast volume" />
      <SubProxy>
        <Proxy name="TetcastVolumeRepresentation"
               proxygroup="representations"
               proxyname="TetcastVolumeRepresentation" />
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="tetcast">
            <!-- The unit distance is shared with the Volume
                 representation's; exposed here under its own name so the
                 tetcast panel shows it too. -->
            <Property name="ScalarOpacityUnitDistance"
                      exposed_name="TetcastScalarOpacityUnitDistance" />
            <Property name="TetcastOpacityPerUnitLength" />
            <Property name="TetcastBlendMode" />
            <Property name="TetcastIsosurfaceValues" />
            <Property name="TetcastIsosurfacesWithVolume" />
            <Property name="TetcastIsosurfaceOpacity" />
            <Property name="Shade" />
            <Property name="TetcastAmbient" />
            <Property name="TetcastDiffuse" />
            <Property name="TetcastSpecular" />
            <Property name="TetcastSpecularPower" />
            <Property name="TetcastSmoothNormals" panel_visibility="advanced" />
            <Property name="TetcastThreads" panel_visibility="advanced" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="tetcast volume" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>

    <Extension name="UniformGridRepresentation">
      <Documentation>Adds the tetcast volume representation (image data and rectilinear grids).</Documentation>
      <RepresentationType subproxy="TetcastVolumeRepresentation"
                          text="tetcast volume" />
      <SubProxy>
        <Proxy name="TetcastVolumeRepresentation"
               proxygroup="representations"
               proxyname="TetcastVolumeRepresentation" />
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="tetcast">
            <!-- The unit distance is shared with the Volume
                 representation's; exposed here under its own name so the
                 tetcast panel shows it too. -->
            <Property name="ScalarOpacityUnitDistance"
                      exposed_name="TetcastScalarOpacityUnitDistance" />
            <Property name="TetcastOpacityPerUnitLength" />
            <Property name="TetcastBlendMode" />
            <Property name="TetcastIsosurfaceValues" />
            <Property name="TetcastIsosurfacesWithVolume" />
            <Property name="TetcastIsosurfaceOpacity" />
            <Property name="Shade" />
            <Property name="TetcastAmbient" />
            <Property name="TetcastDiffuse" />
            <Property name="TetcastSpecular" />
            <Property name="TetcastSpecularPower" />
            <Property name="TetcastSmoothNormals" panel_visibility="advanced" />
            <Property name="TetcastThreads" panel_visibility="advanced" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="tetcast volume" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>

  </ProxyGroup>
</ServerManagerConfiguration>
